# core: crop, boxes, preprocessing, the tracking loop and the exit decision. No file or
# camera I/O.
exot_layer(exot_core)
target_link_libraries(exot_core PUBLIC exot_model)
