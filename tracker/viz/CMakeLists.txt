# viz: annotated frames, plots, the raster and its bitmap font.
exot_layer(exot_viz)
target_link_libraries(exot_viz PUBLIC exot_io)
