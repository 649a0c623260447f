# Examples. franka_grasp is written against libfranka's API; libfranka is not in Debian, so unless
# a real libfranka is found (find_package(Franka), target Franka::Franka) it compiles against the
# clearly labelled stand-in headers in franka_stub/.
# sim_grasp (below) drives the simulated Panda through the same API.
if(TARGET seegrasp::control)
  add_executable(franka_grasp franka_grasp.cpp)
  find_package(Franka QUIET)
  if(Franka_FOUND)
    target_link_libraries(franka_grasp PRIVATE Franka::Franka)
  else()
    target_include_directories(franka_grasp PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/franka_stub)
  endif()
  target_link_libraries(franka_grasp PRIVATE seegrasp::control Threads::Threads)
  if(SEEGRASP_BUILD_TESTS)
    # A smoke run: the whole threading and 1 kHz path with an untrained network, on the stub
    # robot that throws if a command breaks the Panda's limits.
    add_test(NAME example_franka_grasp_smoke COMMAND franka_grasp --random-model --seconds 1)
    # Camera, gripper, network and 1 kHz threads: one of the ThreadSanitizer runs.
    set_tests_properties(example_franka_grasp_smoke PROPERTIES TIMEOUT 60 LABELS threads
      PASS_REGULAR_EXPRESSION "converged|stopped after")
    if(TARGET threaded_tests)
      add_dependencies(threaded_tests franka_grasp)
    endif()
  endif()
endif()

# sim_grasp drives the simulated Panda through the same API (AsyncController, the 1 kHz
# CommandFilter, WidthStreamer); it needs the simulator, hence the eval module.
if(TARGET seegrasp::eval)
  add_executable(sim_grasp sim_grasp.cpp)
  target_link_libraries(sim_grasp PRIVATE seegrasp::eval Threads::Threads)
  if(SEEGRASP_BUILD_TESTS)
    add_test(NAME example_sim_grasp_smoke COMMAND sim_grasp --expert --lockstep --seconds 8)
    set_tests_properties(example_sim_grasp_smoke PROPERTIES TIMEOUT 120)  # exit 0 = grasped
  endif()
endif()
