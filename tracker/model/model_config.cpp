#include "tracker/model/model_config.h"

#include <sstream>

#include "weights_format/weights_file.h"

namespace exot {
namespace {

[[noreturn]] void bad(const WeightsConfig& cfg, const std::string& key, const std::string& what) {
    throw WeightsError(cfg.source + ": config key '" + key + "' " + what);
}

int positive_int(const WeightsConfig& cfg, const std::string& key, int64_t max = 1 << 20) {
    const int64_t v = cfg.i64(key);
    if (v < 1 || v > max) bad(cfg, key, "must be in 1.." + std::to_string(max) + ", got " + std::to_string(v));
    return static_cast<int>(v);
}

double positive_double(const WeightsConfig& cfg, const std::string& key) {
    const double v = cfg.f64(key);
    if (!(v > 0)) bad(cfg, key, "must be > 0");
    return v;
}

template <size_t N>
std::array<int, N> int_array(const WeightsConfig& cfg, const std::string& key) {
    const std::vector<int64_t> v = cfg.i64_list(key);
    if (v.size() != N) bad(cfg, key, "needs " + std::to_string(N) + " values");
    std::array<int, N> out{};
    for (size_t i = 0; i < N; ++i) {
        if (v[i] < 1 || v[i] > (1 << 20)) bad(cfg, key, "has a value out of range");
        out[i] = static_cast<int>(v[i]);
    }
    return out;
}

std::array<float, 3> float3(const WeightsConfig& cfg, const std::string& key) {
    const std::vector<double> v = cfg.f64_list(key);
    if (v.size() != 3) bad(cfg, key, "needs 3 values (R,G,B)");
    return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

template <typename T>
std::string join(const T& v) {
    std::ostringstream o;
    for (size_t i = 0; i < v.size(); ++i) o << (i ? "," : "") << v[i];
    return o.str();
}

}  // namespace

const char* odin_version_name(OdinVersion v) {
    switch (v) {
        case OdinVersion::H: return "h";
        case OdinVersion::G: return "g";
        default: return "ori";
    }
}

bool parse_odin_version(const std::string& s, OdinVersion* out) {
    if (s == "ori") *out = OdinVersion::Ori;
    else if (s == "h") *out = OdinVersion::H;
    else if (s == "g") *out = OdinVersion::G;
    else return false;
    return true;
}

const char* ood_head_input_name(OodHeadInput v) {
    switch (v) {
        case OodHeadInput::EncFeat: return "enc_feat";
        case OodHeadInput::SimFeat: return "sim_feat";
        case OodHeadInput::Hs: return "hs";
        default: return "backbone";
    }
}

const char* ood_head_type_name(OodHeadType v) {
    switch (v) {
        case OodHeadType::Cos: return "cos";
        case OodHeadType::Euc: return "euc";
        case OodHeadType::Cls: return "cls";
        default: return "ori";
    }
}

bool parse_ood_head_input(const std::string& s, OodHeadInput* out) {
    for (OodHeadInput v : {OodHeadInput::Backbone, OodHeadInput::EncFeat, OodHeadInput::SimFeat, OodHeadInput::Hs})
        if (s == ood_head_input_name(v)) {
            *out = v;
            return true;
        }
    return false;
}

bool parse_ood_head_type(const std::string& s, OodHeadType* out) {
    for (OodHeadType v : {OodHeadType::Ori, OodHeadType::Cos, OodHeadType::Euc, OodHeadType::Cls})
        if (s == ood_head_type_name(v)) {
            *out = v;
            return true;
        }
    return false;
}

std::string ood_variant_problem(OodHeadInput in, OodHeadType type) {
    // Upstream's cos, euc and cls heads all start with the reduce convolutions over a 20x20 map,
    // which the 256-vector hs cannot feed (only the ori head has a variant without them).
    if (in == OodHeadInput::Hs && type != OodHeadType::Ori)
        return std::string("the ") + ood_head_type_name(type) +
               " head starts with reduce convolutions over the 20x20 search map, which the decoder output "
               "vector (hs, 256 values) cannot feed; upstream fails on it too";
    return "";
}

const char* ood_variant_paper_name(OodHeadInput in, OodHeadType type) {
    if (type != OodHeadType::Ori) return "";
    switch (in) {
        case OodHeadInput::Backbone: return "EXOT";
        case OodHeadInput::EncFeat: return "EXOT-e";
        case OodHeadInput::SimFeat: return "EXOT-s";
        case OodHeadInput::Hs: return "EXOT-tq";
    }
    return "";
}

int ExotConfig::backbone_channels() const {
    return backbone_width * (1 << (static_cast<int>(backbone_layers.size()) - 1)) * 4;
}

int ExotConfig::sequence_length() const {
    return 2 * template_feat() * template_feat() + search_feat() * search_feat();
}

ExotConfig parse_exot_config(const WeightsConfig& cfg) {
    ExotConfig c;
    c.model = cfg.str("model");
    if (c.model != "exot-st") bad(cfg, "model", "is '" + c.model + "', this engine runs 'exot-st'");
    c.backbone = cfg.str("backbone");
    if (c.backbone != "resnet50") bad(cfg, "backbone", "is '" + c.backbone + "', expected a bottleneck ResNet ('resnet50')");
    const std::vector<int64_t> layers = cfg.i64_list("backbone_layers");
    if (layers.size() != 3) bad(cfg, "backbone_layers", "needs 3 block counts (layer1..layer3)");
    c.backbone_layers.clear();
    for (int64_t n : layers) {
        if (n < 1 || n > 64) bad(cfg, "backbone_layers", "has a block count out of 1..64");
        c.backbone_layers.push_back(static_cast<int>(n));
    }
    c.backbone_width = positive_int(cfg, "backbone_width", 4096);
    c.hidden_dim = positive_int(cfg, "hidden_dim", 8192);
    c.num_heads = positive_int(cfg, "num_heads", 256);
    if (c.hidden_dim % c.num_heads) bad(cfg, "num_heads", "does not divide hidden_dim");
    c.ffn_dim = positive_int(cfg, "ffn_dim", 65536);
    c.enc_layers = positive_int(cfg, "enc_layers", 64);
    c.dec_layers = positive_int(cfg, "dec_layers", 64);
    c.num_queries = positive_int(cfg, "num_queries", 1);
    c.corner_channels = int_array<4>(cfg, "corner_channels");
    c.cls_head_layers = positive_int(cfg, "cls_head_layers", 16);
    const int64_t ood = cfg.i64("ood_head");
    if (ood != 0 && ood != 1) bad(cfg, "ood_head", "must be 0 or 1");
    c.ood_head = ood == 1;
    if (c.ood_head) {
        c.ood_classes = positive_int(cfg, "ood_classes", 100000);
        c.ood_reduce_dim = positive_int(cfg, "ood_reduce_dim", 8192);
        c.ood_mlp_dims = int_array<2>(cfg, "ood_mlp_dims");
        // Files written before the variants existed hold the default, backbone / ori.
        if (cfg.has("ood_head_input") && !parse_ood_head_input(cfg.str("ood_head_input"), &c.ood_input))
            bad(cfg, "ood_head_input", "must be backbone, enc_feat, sim_feat or hs");
        if (cfg.has("ood_head_type") && !parse_ood_head_type(cfg.str("ood_head_type"), &c.ood_type))
            bad(cfg, "ood_head_type", "must be ori, cos, euc or cls");
        const std::string why = ood_variant_problem(c.ood_input, c.ood_type);
        if (!why.empty()) bad(cfg, "ood_head_type", "'" + std::string(ood_head_type_name(c.ood_type)) +
                                                        "' cannot run on ood_head_input 'hs': " + why);
    }
    c.feature_stride = positive_int(cfg, "feature_stride", 64);
    if (c.feature_stride != 16) bad(cfg, "feature_stride", "must be 16 (ResNet to layer3)");
    c.template_size = positive_int(cfg, "template_size", 4096);
    c.search_size = positive_int(cfg, "search_size", 4096);
    if (c.template_size % 16 || c.search_size % 16)
        bad(cfg, c.template_size % 16 ? "template_size" : "search_size", "must be a multiple of 16");
    c.template_factor = positive_double(cfg, "template_factor");
    c.search_factor = positive_double(cfg, "search_factor");
    c.norm_mean = float3(cfg, "norm_mean");
    c.norm_std = float3(cfg, "norm_std");
    for (float s : c.norm_std)
        if (!(s > 0)) bad(cfg, "norm_std", "must be > 0");
    c.update_interval = positive_int(cfg, "update_interval", 1 << 30);
    c.update_threshold = cfg.f64("update_threshold");
    c.odin_epsilon = cfg.f64("odin_epsilon");
    if (c.odin_epsilon < 0) bad(cfg, "odin_epsilon", "must be >= 0");
    if (!parse_odin_version(cfg.str("odin_version"), &c.odin_version))
        bad(cfg, "odin_version", "must be ori, h or g");
    if (c.ood_head && c.ood_type == OodHeadType::Cls && c.odin_version == OdinVersion::G)
        bad(cfg, "odin_version", "is 'g', but the cls head has no g (its score is the maximum logit: use ori)");
    c.exit_threshold = cfg.f64("exit_threshold");
    c.exit_window = positive_int(cfg, "exit_window", 1 << 20);
    if (cfg.has("exit_hold")) {
        const int64_t hold = cfg.i64("exit_hold");
        if (hold != 0 && hold != 1) bad(cfg, "exit_hold", "must be 0 or 1");
        c.exit_hold = hold == 1;
    }
    return c;
}

std::string describe_config(const ExotConfig& c) {
    std::ostringstream o;
    o << "  model            " << c.model << " (backbone " << c.backbone << ", blocks " << join(c.backbone_layers)
      << ", width " << c.backbone_width << ", " << c.backbone_channels() << " channels at stride "
      << c.feature_stride << ")\n"
      << "  transformer      hidden " << c.hidden_dim << ", " << c.num_heads << " heads, ffn " << c.ffn_dim << ", "
      << c.enc_layers << " encoder + " << c.dec_layers << " decoder layers, " << c.num_queries << " query\n"
      << "  heads            corner " << join(c.corner_channels) << ", confidence MLP " << c.cls_head_layers
      << " layers, OOD head " << (c.ood_head ? "yes" : "no (no exit-awareness)");
    if (c.ood_head) {
        o << " (" << c.ood_classes << " classes, ";
        if (c.ood_has_reduce()) o << "reduce " << c.ood_reduce_dim << ", ";
        o << "mlp " << join(c.ood_mlp_dims) << ")\n"
          << "  OOD variant      head input " << ood_head_input_name(c.ood_input) << ", head "
          << ood_head_type_name(c.ood_type);
        const std::string paper = ood_variant_paper_name(c.ood_input, c.ood_type);
        if (!paper.empty()) o << " (paper: " << paper << ")";
        if (c.ood_input == OodHeadInput::Hs)
            o << "; no reduce convolutions (upstream's ODIN_large_MLP: our reading of EXOT-tq)";
        if (c.ood_type == OodHeadType::Cls)
            o << "; perturbed re-run in the gradient's layout (our reading: upstream's cls re-run fails)";
    }
    o << "\n"
      << "  template         " << c.template_size << " px, factor " << c.template_factor << " (" << c.template_feat()
      << "x" << c.template_feat() << " tokens)\n"
      << "  search           " << c.search_size << " px, factor " << c.search_factor << " (" << c.search_feat() << "x"
      << c.search_feat() << " tokens; " << c.sequence_length() << " tokens in all)\n"
      << "  normalisation    mean " << join(c.norm_mean) << ", std " << join(c.norm_std) << "\n"
      << "  template update  every " << c.update_interval << " frames when conf > " << c.update_threshold << "\n"
      << "  exit decision    ODIN " << odin_version_name(c.odin_version) << ", epsilon " << c.odin_epsilon
      << ", exit when the " << c.exit_window << "-frame average < " << c.exit_threshold
      << (c.exit_hold ? "; search state held while the frame's score is below it" : "") << "\n";
    return o.str();
}

}  // namespace exot
