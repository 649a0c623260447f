seegrasp_add_test(eval_metrics_test SOURCES metrics_test.cpp LIBS seegrasp::eval)
seegrasp_add_test(eval_grasp_judge_test SOURCES grasp_judge_test.cpp LIBS seegrasp::eval)
seegrasp_add_test(eval_baselines_test SOURCES baselines_test.cpp LIBS seegrasp::eval)
seegrasp_add_test(eval_evaluation_json_test SOURCES evaluation_json_test.cpp LIBS seegrasp::eval)
seegrasp_add_test(eval_closed_loop_test SOURCES closed_loop_test.cpp
  LIBS seegrasp::eval)
seegrasp_add_test(eval_perception_test SOURCES perception_test.cpp LIBS seegrasp::eval)

# The CLI refuses bad options with a message that names them.
if(TARGET seegrasp)
  add_test(NAME eval_cli_requires_model_for_policy
           COMMAND seegrasp eval --controller policy --episodes 1)
  set_tests_properties(eval_cli_requires_model_for_policy PROPERTIES
    PASS_REGULAR_EXPRESSION "the policy controller needs a model file")
  add_test(NAME eval_cli_rejects_unknown_scenario
           COMMAND seegrasp eval --controller expert --scenario upside-down)
  set_tests_properties(eval_cli_rejects_unknown_scenario PROPERTIES
    PASS_REGULAR_EXPRESSION "--scenario = \"upside-down\": expected one of")
  add_test(NAME eval_cli_rejects_speed_outside_dynamic
           COMMAND seegrasp eval --controller expert --target-speed 0.05)
  set_tests_properties(eval_cli_rejects_speed_outside_dynamic PROPERTIES
    PASS_REGULAR_EXPRESSION "--target-speed applies to --scenario dynamic only")
  add_test(NAME eval_cli_rejects_tilt_in_side_scenario
           COMMAND seegrasp eval --controller expert --scenario side --tilt 30)
  set_tests_properties(eval_cli_rejects_tilt_in_side_scenario PROPERTIES
    PASS_REGULAR_EXPRESSION "--tilt applies to the table scenarios")
  add_test(NAME eval_cli_rejects_non_mp4_video
           COMMAND seegrasp eval --controller expert --episode-video out.avi)
  set_tests_properties(eval_cli_rejects_non_mp4_video PROPERTIES
    PASS_REGULAR_EXPRESSION "expected a file name ending in .mp4")
  # A spelling retired in version 1 names its successor.
  add_test(NAME eval_cli_refuses_the_retired_video_option
           COMMAND seegrasp eval --controller expert --video out.mp4)
  set_tests_properties(eval_cli_refuses_the_retired_video_option PROPERTIES
    PASS_REGULAR_EXPRESSION "eval --video was renamed in seegrasp 1.0: use --episode-video")
  add_test(NAME eval_cli_rejects_bad_ball_radius
           COMMAND seegrasp eval --controller expert --ball-radius 0.05,0.02)
  set_tests_properties(eval_cli_rejects_bad_ball_radius PROPERTIES
    PASS_REGULAR_EXPRESSION "ball_radius_max")
endif()
if(TARGET seegrasp)
  add_test(NAME eval_cli_rejects_feed_forward_for_the_policy
           COMMAND seegrasp eval --controller ibvs --feed-forward --episodes 1)
  set_tests_properties(eval_cli_rejects_feed_forward_for_the_policy PROPERTIES
    PASS_REGULAR_EXPRESSION "expert_feed_forward = true: expected false for the ibvs controller")
endif()

# The perception options refuse combinations that would do nothing.
if(TARGET seegrasp)
  add_test(NAME eval_cli_rejects_image_detector_on_exact_camera
           COMMAND seegrasp eval --controller ibvs --detector hsv --episodes 1)
  set_tests_properties(eval_cli_rejects_image_detector_on_exact_camera PROPERTIES
    PASS_REGULAR_EXPRESSION "perception.detector = hsv.*needs the colour camera")
  add_test(NAME eval_cli_rejects_scene_options_without_colour_camera
           COMMAND seegrasp eval --controller ibvs --distractors 2 --episodes 1)
  set_tests_properties(eval_cli_rejects_scene_options_without_colour_camera PROPERTIES
    PASS_REGULAR_EXPRESSION "change the colour camera's scene: expected camera = rgb")
  add_test(NAME eval_cli_rejects_noise_sweep_without_noise
           COMMAND seegrasp eval --controller ibvs --noise-scale 0,1 --episodes 1)
  set_tests_properties(eval_cli_rejects_noise_sweep_without_noise PROPERTIES
    PASS_REGULAR_EXPRESSION "noise_scale sweeps the detection noise, and there is none")
  add_test(NAME eval_cli_rejects_a_controller_named_twice
           COMMAND seegrasp eval --controller ibvs,ibvs --episodes 1)
  set_tests_properties(eval_cli_rejects_a_controller_named_twice PROPERTIES
    PASS_REGULAR_EXPRESSION "ibvs is named twice")
endif()
