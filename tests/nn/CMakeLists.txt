seegrasp_add_test(nn_safetensors_test SOURCES safetensors_test.cpp LIBS seegrasp::nn)
