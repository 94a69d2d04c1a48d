# Episode rendering: top-down frames, PNG (libpng), GIF (giflib), MP4
# (ffmpeg), the HTML replay viewer. Needs the simulator only, so `sarad sim`
# renders without LibTorch.
find_package(PNG REQUIRED)
find_package(GIF REQUIRED)
# The viewer's page, style and script are files of their own, embedded into
# the library at build time (the page stays one self-contained file).
set(SARAD_VIEWER_ASSETS viewer/viewer.html viewer/viewer.css viewer/viewer.js)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SARAD_VIEWER_ASSETS})
foreach(kind HTML CSS JS)
  string(TOLOWER ${kind} extension)
  file(READ viewer/viewer.${extension} SARAD_VIEWER_${kind})
endforeach()
configure_file(viewer_assets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp @ONLY)
sarad_library(sarad_render recording.cpp png.cpp gif.cpp video.cpp viewer.cpp render.cpp trajectory.cpp
              ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp)
target_link_libraries(sarad_render PUBLIC sarad_sim sarad_policy PRIVATE PNG::PNG GIF::GIF nlohmann_json::nlohmann_json)
