# weights_format: the .exot file spec (FORMAT.md) and its validating reader. Knows nothing else.
exot_layer(exot_weights)
