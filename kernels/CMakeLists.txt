# kernels: gemm/, conv/, attention/, ops/, each with its portable reference and its x86/
# variants (compiled with their ISA's flags, chosen at run time through engine/cpu_features.h).
exot_layer(exot_kernels)
target_link_libraries(exot_kernels PUBLIC exot_engine)
