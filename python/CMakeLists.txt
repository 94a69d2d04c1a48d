# The sarad Python package: the modules in python/sarad and the extension
# sarad._core, laid out together in build/python (`make python`; the tests'
# PYTHONPATH). `pip install .` builds the same target through setup.py.
#
# Python is found by path: Debian's /usr/bin/python3 unless
# -DPython_EXECUTABLE=... says otherwise (the python3 first on PATH may be
# another build that sees none of Debian's packages).
if(EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the package is built for and tested with")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

set(SARAD_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE PATH "Where the built package is laid out")
pybind11_add_module(sarad_core MODULE core/module.cpp core/env.cpp core/vector_env.cpp core/expert.cpp core/shield.cpp)
set_target_properties(sarad_core PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${SARAD_PYTHON_DIR}/sarad)
target_include_directories(sarad_core PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
# No LibTorch: the torch-free safety library and the config reader's objects.
target_link_libraries(sarad_core PRIVATE sarad_train_config sarad_sim sarad_policy sarad_scene sarad_render sarad_expert
                      sarad_safety_without_torch)

file(GLOB SARAD_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sarad/*.py ${CMAKE_CURRENT_SOURCE_DIR}/sarad/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/sarad/py.typed)
set(SARAD_PYTHON_COPIES)
foreach(source ${SARAD_PYTHON_SOURCES})
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${SARAD_PYTHON_DIR}/sarad/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${SARAD_PYTHON_DIR}/sarad/${name}
                     DEPENDS ${source})
  list(APPEND SARAD_PYTHON_COPIES ${SARAD_PYTHON_DIR}/sarad/${name})
endforeach()
add_custom_target(sarad_python ALL DEPENDS sarad_core ${SARAD_PYTHON_COPIES})
