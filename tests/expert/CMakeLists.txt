seegrasp_add_test(expert_field_test SOURCES expert_field_test.cpp LIBS seegrasp::expert)
