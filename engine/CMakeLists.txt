# engine: tensors, the graph and its buffer plan, the thread pool, CPU features. Knows no
# kernel and no model.
exot_layer(exot_engine)
target_link_libraries(exot_engine PUBLIC Threads::Threads)
