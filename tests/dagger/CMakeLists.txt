# DAgger: the mixture, the aggregate dataset, one tiny round end to end and its resume. Tiny
# datasets (64 px gray), a network of a few thousand weights, a handful of 1 s episodes.
seegrasp_add_test(dagger_mixture_test SOURCES mixture_test.cpp LIBS seegrasp::dagger)
seegrasp_add_test(dagger_aggregate_test SOURCES aggregate_test.cpp LIBS seegrasp::dagger)
seegrasp_add_test(dagger_run_test SOURCES dagger_run_test.cpp LIBS seegrasp::dagger)
