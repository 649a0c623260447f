seegrasp_add_test(report_figures_test SOURCES figures_test.cpp
  LIBS seegrasp::report seegrasp::eval opencv_imgcodecs)
seegrasp_add_test(report_demo_report_test SOURCES demo_report_test.cpp LIBS seegrasp::report)
if(TARGET seegrasp::dataset)
  seegrasp_add_test(report_contact_sheet_test SOURCES contact_sheet_test.cpp
    LIBS seegrasp::report seegrasp::dataset seegrasp_test_support opencv_imgcodecs)
endif()
seegrasp_add_test(report_round_figure_test SOURCES round_figure_test.cpp
  LIBS seegrasp::report opencv_imgcodecs)
