# seegrasp::dagger: on-policy data (DAgger, Ross, Gordon & Bagnell 2011) behind `seegrasp dagger`
# (docs/dagger.md): the learner mixed with the expert, rollouts through eval's EpisodeRunner with
# the expert's labels recorded, the aggregate dataset, the round loop with resume, rounds.csv and
# its figure (drawn by seegrasp::report). Public headers name eval, expert, dataset and nn types; JSON stays private.
seegrasp_add_module(dagger
  SOURCES
    dagger_config.cpp
    mixture_policy.cpp
    rollouts.cpp
    aggregate_dataset.cpp
    run_files.cpp
    rounds_table.cpp
    run_identity.cpp
    round_rollouts.cpp
    round_training.cpp
    round_evaluation.cpp
    dagger_run.cpp
  PUBLIC seegrasp::eval seegrasp::train seegrasp::expert seegrasp::dataset seegrasp::nn
         seegrasp::control seegrasp::core opencv_core
  PRIVATE seegrasp::report nlohmann_json::nlohmann_json)
