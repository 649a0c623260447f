# The trainer. Tiny datasets and networks: the whole suite runs in seconds.
seegrasp_add_test(train_trainer_config_test SOURCES trainer_config_test.cpp LIBS seegrasp::train)
seegrasp_add_test(train_sample_order_test SOURCES sample_order_test.cpp LIBS seegrasp::train)
# A dataset written by docs/dataset.md's Python snippet (h5py's defaults) trains (skipped
# without /usr/bin/python3's h5py).
seegrasp_add_test(train_h5py_dataset_test SOURCES h5py_dataset_test.cpp LIBS seegrasp::train)
# The loader's background thread (also under ThreadSanitizer: the "threads" label).
seegrasp_add_test(train_batch_loader_test SOURCES batch_loader_test.cpp LIBS seegrasp::train
  LABELS threads)
# HDF5 directly only to corrupt a chunk on purpose.
seegrasp_add_test(train_trainer_test SOURCES trainer_test.cpp
  LIBS seegrasp::train HDF5::HDF5 nlohmann_json::nlohmann_json)
# Against PyTorch's weights after a few SGD and Adam steps (golden files from
# tools/train_parity.py golden tests/train/golden; torch is not needed here).
seegrasp_add_test(train_parity_test SOURCES parity_test.cpp
  LIBS seegrasp::train nlohmann_json::nlohmann_json)
# SIGKILL the CLI at random moments and resume it (a killed run loses nothing).
if(TARGET seegrasp)
  seegrasp_add_test(train_kill_resume_test SOURCES kill_resume_test.cpp LIBS seegrasp::train
    LABELS slow)
  add_dependencies(train_kill_resume_test seegrasp)
  target_compile_definitions(train_kill_resume_test PRIVATE SEEGRASP_CLI="$<TARGET_FILE:seegrasp>")
endif()
# tools/convert_torchvision_alexnet.py into the trainer's --init (skipped without torch). Importing
# torch dominates its time (15 s on a busy 2-core machine): `ctest -LE torch` leaves it out.
seegrasp_add_test(train_convert_init_test SOURCES convert_init_test.cpp LIBS seegrasp::train
  LABELS torch slow)
# Two ranks in two threads with a stand-in for MPI_Allreduce: the data-parallel seam.
seegrasp_add_test(train_data_parallel_test SOURCES data_parallel_test.cpp LIBS seegrasp::train)
