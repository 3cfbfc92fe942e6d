# The model-renderer interface (R_M) and its parallel drivers. Server side.
add_library(ibrac_render STATIC model_renderer.cpp shared_arena.cpp clip.cpp)
target_link_libraries(ibrac_render PUBLIC ibrac_base TBB::tbb)
