// The OOD head's input for each head input (upstream EXOTST1.forward_head, MODEL.HEAD_ABS), in
// the layout the head reads: channel-last search tokens [400, hidden], or the [hidden] vector hs.
//   backbone: the search bottleneck features (before the transformer)
//   enc_feat: the encoder output's search tokens
//   sim_feat: the corner head's opt = enc * (enc . hs), every channel L1-normalised over the
//             search tokens (F.normalize(p=1, dim=1) on (1, tokens, channels))
//   hs:       the decoder output (after decoder.norm)
// No input masks padded tokens. The ODIN gradient stops at this tensor: nothing flows back
// through the normalisation or the attention, as upstream hooks the tensor the head receives.
#pragma once

namespace exot {

// x[t, c] = opt[t, c] / max(sum_t' |opt[t', c]|, 1e-12); l1norm[c] (may be null) = that sum.
// opt and x are [tokens, channels]; x may alias opt.
void sim_feat_normalize(const float* opt, int tokens, int channels, float* x, float* l1norm);

}  // namespace exot
