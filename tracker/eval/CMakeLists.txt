# eval: the benchmarks' datasets (TREK-150, RMOT-223), box and exit metrics, calibration,
# per-sequence files and reports.
exot_layer(exot_eval)
target_link_libraries(exot_eval PUBLIC exot_viz exot_io)
