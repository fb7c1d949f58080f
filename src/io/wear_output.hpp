// Liner wear outputs of a DEM run (README.md, "Outputs"; docs/model.md, "Liner wear"), as
// rates over the averaging window: the friction work and impact energy per cell of the
// mill's surfaces (dem/wear.hpp) and the wear depth rate they give with the case's Archard
// and impact coefficients.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "dem/wear.hpp"
#include "geometry/liner.hpp"

namespace millsim {

// summary.json "wear": the coefficients, the window, and per part (each analytic part and
// liner by name) its area, shear-work and impact-energy rates (W), wear volume rate and its
// mean and largest depth rate (mm per 1000 h).
nlohmann::json wear_summary(const WearMap& wear, double window_s);

// DIR/wear/cells.csv (every cell), DIR/wear/<part>.vtp (each liner's facets in the mill frame
// with the cells' rates as cell data) and DIR/profiles/lifter_wear_profile.csv (the depth rate
// against the height above the shell on the bars' and the liners' leading and trailing faces).
void write_wear_files(const std::filesystem::path& dir, const WearMap& wear,
                      const std::vector<Liner>& liners, double window_s);

}  // namespace millsim
