# The seegrasp CLI. Each module's commands are compiled in only when the module exists.
add_executable(seegrasp main.cpp inspect.cpp)
target_compile_definitions(seegrasp PRIVATE SEEGRASP_VERSION="${PROJECT_VERSION}")
target_link_libraries(seegrasp PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json seegrasp::core)
# The CLI parses options and calls the libraries, where the work is done. Its files are heavy to
# compile (header-only CLI11 and nlohmann-json in each) and gain nothing from -O3.
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  target_compile_options(seegrasp PRIVATE -O1)
endif()

# <module>:<command files, comma-separated> (a ";" would split the entry itself: CMake lists)
# The order in which they are offered is main.cpp's list.
set(seegrasp_cli_commands
  "nn:predict.cpp,inspect_model.cpp"
  "sim:render.cpp"
  "expert:generate.cpp"
  "dataset:inspect_dataset.cpp"
  "train:train.cpp,inspect_checkpoint.cpp"
  "servo:servo.cpp"
  "report:eval.cpp,demo.cpp"
  "dagger:dagger.cpp")
foreach(entry ${seegrasp_cli_commands})
  string(REPLACE ":" ";" parts "${entry}")
  string(REPLACE "," ";" parts "${parts}")
  list(GET parts 0 module)
  list(REMOVE_AT parts 0)
  if(TARGET seegrasp::${module})
    target_link_libraries(seegrasp PRIVATE seegrasp::${module})
    string(TOUPPER ${module} upper)
    target_compile_definitions(seegrasp PRIVATE SEEGRASP_HAVE_${upper}=1)
  endif()
  foreach(file ${parts})
    if(TARGET seegrasp::${module} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${file})
      target_sources(seegrasp PRIVATE ${file})
    endif()
  endforeach()
endforeach()
# `seegrasp bench`: its sections are bench/'s (seegrasp_bench), those of the modules built.
target_sources(seegrasp PRIVATE bench.cpp)
target_link_libraries(seegrasp PRIVATE seegrasp_bench)
# mpirun -np N seegrasp train/generate: only with SEEGRASP_WITH_MPI.
if(TARGET seegrasp::parallel)
  target_link_libraries(seegrasp PRIVATE seegrasp::parallel)
  target_compile_definitions(seegrasp PRIVATE SEEGRASP_HAVE_PARALLEL=1)
endif()
# servo: ONNX detectors (vision_dnn), photos in and annotated PNGs out (vision_io), videos and
# cameras (videoio).
if(TARGET seegrasp::servo)
  find_package(OpenCV 4 REQUIRED COMPONENTS videoio)
  target_link_libraries(seegrasp PRIVATE seegrasp::vision_dnn seegrasp::vision_io opencv_videoio)
endif()
# predict, render and the figures read and write image files.
if(TARGET seegrasp::vision_io)
  target_link_libraries(seegrasp PRIVATE seegrasp::vision_io)
endif()
if(TARGET seegrasp::nn)
  target_link_libraries(seegrasp PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
endif()
install(TARGETS seegrasp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
