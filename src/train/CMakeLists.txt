# The trainer: TrainerConfig, the sample order, the prefetching loader, checkpoints,
# the log and the Trainer itself. HDF5 stays inside seegrasp::dataset.
seegrasp_add_module(train
  SOURCES
    batch_loader.cpp
    checkpoint.cpp
    dataset_setup.cpp
    sample_order.cpp
    run_folder.cpp
    trainer.cpp
    trainer_config.cpp
    training_log.cpp
  PUBLIC seegrasp::nn seegrasp::dataset seegrasp::core Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json)
# GCC 12 false positive -Wrestrict inside std::string concatenation (GCC bug 105329).
set_source_files_properties(batch_loader.cpp checkpoint.cpp training_log.cpp PROPERTIES COMPILE_OPTIONS -Wno-restrict)
