#include "../sections.hpp"

namespace seegrasp::bench {

nlohmann::json presets_section(const Options& options);   // presets.cpp
nlohmann::json sim_section(const Options& options);       // sim.cpp
nlohmann::json generate_section(const Options& options);  // generate.cpp
nlohmann::json control_section(const Options& options);   // control.cpp
nlohmann::json precision_section(const Options& options);  // precision.cpp

const std::vector<Section>& sections() {
  static const std::vector<Section> all = {
#if defined(SEEGRASP_HAVE_NN)
    {"presets", presets_section},
#endif
#if defined(SEEGRASP_HAVE_SIM)
    {"sim", sim_section},
#endif
#if defined(SEEGRASP_HAVE_EXPERT)
    {"generate", generate_section},
#endif
#if defined(SEEGRASP_HAVE_CONTROL)
    {"control", control_section},
#endif
#if defined(SEEGRASP_HAVE_TRAIN)
    {"precision", precision_section},
#endif
  };
  return all;
}

}  // namespace seegrasp::bench
