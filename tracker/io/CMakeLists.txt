# io: frame sources (folders, video files, V4L2 cameras), image codecs, result writers.
find_path(STB_INCLUDE stb_image.h PATHS /usr/include/stb REQUIRED)

# The image codecs (stb_image, stb_image_write) are their own target: the public API links
# them (api::load_image) without the frame sources, so the installed package needs no OpenCV.
add_library(exot_codecs STATIC image_codec.cpp jpeg_check.cpp png_writer.cpp atomic_file.cpp)
target_include_directories(exot_codecs PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_include_directories(exot_codecs PRIVATE ${STB_INCLUDE})
target_link_libraries(exot_codecs PUBLIC exot_core)

exot_layer(exot_io EXCLUDE "/(image_codec|jpeg_check|png_writer|atomic_file)\\.cpp$")
target_link_libraries(exot_io PUBLIC exot_codecs exot_core)

# Video files, OpenCV cameras and video output live in *_opencv.cpp only: compiled in the
# dynamic build when OpenCV videoio is found (Debian: libopencv-videoio-dev). The static
# build cannot link Debian's libopencv_videoio.a (GStreamer and friends have no static
# archives); it reads folders and V4L2 cameras (frame_source_v4l2.cpp).
set(EXOT_HAVE_VIDEOIO OFF PARENT_SCOPE)
if(NOT EXOT_STATIC)
  find_path(OPENCV_VIDEOIO_INCLUDE opencv2/videoio.hpp PATHS /usr/include/opencv4)
  find_library(OPENCV_VIDEOIO_LIB opencv_videoio)
  find_library(OPENCV_CORE_LIB opencv_core)
  if(OPENCV_VIDEOIO_INCLUDE AND OPENCV_VIDEOIO_LIB AND OPENCV_CORE_LIB)
    set(EXOT_HAVE_VIDEOIO ON PARENT_SCOPE)
    target_sources(exot_io PRIVATE frame_source_opencv.cpp video_writer_opencv.cpp)
    target_include_directories(exot_io PRIVATE ${OPENCV_VIDEOIO_INCLUDE})
    target_compile_definitions(exot_io PRIVATE EXOT_HAVE_VIDEOIO=1)
    target_link_libraries(exot_io PRIVATE ${OPENCV_VIDEOIO_LIB} ${OPENCV_CORE_LIB})
  else()
    message(STATUS "OpenCV videoio not found (Debian: libopencv-videoio-dev): no video files; cameras through V4L2")
  endif()
endif()
