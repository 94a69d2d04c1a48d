# Episode rendering: top-down frames, PNG (zlib), GIF (own LZW), MP4 (ffmpeg),
# the HTML replay viewer. Needs the simulator only, so `sarad sim` renders
# without LibTorch.
find_package(ZLIB REQUIRED)
sarad_library(sarad_render image.cpp frame.cpp recording.cpp png.cpp gif.cpp video.cpp viewer.cpp render.cpp trajectory.cpp)
target_link_libraries(sarad_render PUBLIC sarad_sim PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
