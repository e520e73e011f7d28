// The EXOT model's hyper-parameters and tracker defaults, read from a weights file's config
// section (keys in weights_format/FORMAT.md) and checked for consistency.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace exot {

class WeightsConfig;

enum class OdinVersion { Ori, H, G };  // score = max f, max h, or g
const char* odin_version_name(OdinVersion v);
bool parse_odin_version(const std::string& s, OdinVersion* out);

// What the OOD head reads (upstream MODEL.HEAD_ABS): the search bottleneck features, the
// encoder's search tokens, the corner head's similarity features L1-normalised per channel over
// the search tokens, or the decoder output vector.
enum class OodHeadInput { Backbone, EncFeat, SimFeat, Hs };
// Which head (upstream MODEL.ODIN_TYPE): Generalized-ODIN with a linear, cosine or euclidean h,
// or a plain classifier whose maximum logit is the score.
enum class OodHeadType { Ori, Cos, Euc, Cls };
const char* ood_head_input_name(OodHeadInput v);
const char* ood_head_type_name(OodHeadType v);
bool parse_ood_head_input(const std::string& s, OodHeadInput* out);
bool parse_ood_head_type(const std::string& s, OodHeadType* out);
// Empty when upstream can build the combination, otherwise why not.
std::string ood_variant_problem(OodHeadInput in, OodHeadType type);
// The paper's name of a variant (Table II), or "" when it has none.
const char* ood_variant_paper_name(OodHeadInput in, OodHeadType type);

struct ExotConfig {
    std::string model = "exot-st";
    std::string backbone = "resnet50";
    std::vector<int> backbone_layers{3, 4, 6};
    int backbone_width = 64;
    int hidden_dim = 256;
    int num_heads = 8;
    int ffn_dim = 2048;
    int enc_layers = 6;
    int dec_layers = 6;
    int num_queries = 1;
    std::array<int, 4> corner_channels{256, 128, 64, 32};
    int cls_head_layers = 3;
    bool ood_head = true;
    int ood_classes = 53;
    int ood_reduce_dim = 512;
    std::array<int, 2> ood_mlp_dims{256, 256};
    OodHeadInput ood_input = OodHeadInput::Backbone;   // config key ood_head_input (absent: backbone)
    OodHeadType ood_type = OodHeadType::Ori;           // config key ood_head_type (absent: ori)
    // The head has the reduce convolutions (every input but hs, which is one vector).
    bool ood_has_reduce() const { return ood_input != OodHeadInput::Hs; }
    int template_size = 128;
    double template_factor = 2.0;
    int search_size = 320;
    double search_factor = 5.0;
    int feature_stride = 16;
    std::array<float, 3> norm_mean{0.485f, 0.456f, 0.406f};
    std::array<float, 3> norm_std{0.229f, 0.224f, 0.225f};
    int update_interval = 10;
    double update_threshold = 0.5;
    double odin_epsilon = 0.0025;
    OdinVersion odin_version = OdinVersion::Ori;
    double exit_threshold = 0.55;
    int exit_window = 20;
    // Hold the search state on frames whose perturbed score is below exit_threshold or whose
    // box has collapsed below 1/16 of the initial area: the crop
    // stays where the target was last seen, at the initial box's size, instead of following a
    // prediction made without the target (which shrinks the box and drifts it away, so a
    // returning target falls outside the search region). Not in upstream EXOT; off unless
    // the file says exit_hold = 1.
    bool exit_hold = false;

    // Derived sizes.
    int backbone_channels() const;       // layer3 outputs (1024 for ResNet-50)
    int template_feat() const { return template_size / feature_stride; }   // 8
    int search_feat() const { return search_size / feature_stride; }       // 20
    int sequence_length() const;         // 2 templates + search tokens (528)
    int head_dim() const { return hidden_dim / num_heads; }
};

// Throws WeightsError "FILE: config key 'k' ..." for a missing, malformed or inconsistent value.
ExotConfig parse_exot_config(const WeightsConfig& cfg);

// Human-readable "key = value" lines, for `exot info`.
std::string describe_config(const ExotConfig& c);

}  // namespace exot
