# model: the EXOT network built from the weights file into an engine graph of kernels, the OOD
# head and its hand-derived backward.
exot_layer(exot_model)
target_link_libraries(exot_model PUBLIC exot_kernels exot_weights)
