#include "state_io.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <vector>

#include "csv_table.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/core/output_file.hpp"

namespace fs = std::filesystem;

namespace grainpile::app {

namespace {

template <class Fn>
void writeAtomically(const fs::path& path, Fn&& body) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << std::setprecision(17);
    body(out);
  });
}

}  // namespace

void writeStateCsv(const fs::path& path, const State& s, const model::System& system) {
  writeAtomically(path, [&](std::ostream& out) {
    out << "# grainpile state box_width_m=" << system.boxWidth() << " time_s=" << s.time << "\n";
    out << "x_m,y_m,vx_m_s,vy_m_s,radius_m,mass_kg\n";
    for (std::size_t i = 0; i < s.grainCount; ++i) {
      const long k = long(i);
      out << s.posX()[k] << ',' << s.posY()[k] << ',' << s.velX()[k] << ',' << s.velY()[k] << ','
          << system.radius()[i] << ',' << system.mass()[i] << '\n';
    }
  });
}

model::Pile readStateCsv(std::istream& in, const std::string& name, const GrainParams& grain, double maxOverlap) {
  const std::string where = "pile.initial_state: " + name;
  auto refuse = [&](std::size_t line, const std::string& what) {
    throw ConfigError(where + " line " + std::to_string(line) + ": " + what);
  };
  grain.validate();
  CsvTable table;
  try {
    table = CsvTable::parse(in, name);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("pile.initial_state: ") + e.what());
  }
  double boxWidth = NAN;
  for (const CsvTable::Comment& comment : table.comments()) {
    const std::string& line = comment.text;
    const auto pos = line.find("box_width_m=");
    if (pos == std::string::npos) continue;
    const auto end = line.find(' ', pos);
    const std::string value = line.substr(pos + 12, end == std::string::npos ? std::string::npos : end - pos - 12);
    const auto parsed = parseCsvNumber(value);
    if (!parsed || !std::isfinite(*parsed) || *parsed <= 0)
      refuse(comment.number, "box_width_m must be a number > 0 (got \"" + value + "\")");
    boxWidth = *parsed;
  }
  static const std::vector<std::string> kHeader = {"x_m", "y_m", "vx_m_s", "vy_m_s", "radius_m", "mass_kg"};
  if (table.hasHeader() && table.header().fields != kHeader)
    refuse(table.header().number, "expected the header x_m,y_m,vx_m_s,vy_m_s,radius_m,mass_kg");
  std::vector<double> cols[6];
  std::vector<std::size_t> lineOf;  // line number of each grain
  for (const CsvTable::Line& row : table.rows()) {
    if (row.fields.size() != 6)
      refuse(row.number, "expected 6 columns (got " + std::to_string(row.fields.size()) + ")");
    for (std::size_t c = 0; c < 6; ++c) {
      const std::string& cell = row.fields[c];
      const auto v = parseCsvNumber(cell);
      if (!v || !std::isfinite(*v))
        refuse(row.number, "column " + std::to_string(c + 1) + " is not a finite number (\"" + cell + "\")");
      cols[c].push_back(*v);
    }
    lineOf.push_back(row.number);
  }
  if (!std::isfinite(boxWidth))
    throw ConfigError(where + " has no \"# ... box_width_m=<L>\" line");
  if (!table.hasHeader()) throw ConfigError(where + " has no header line x_m,y_m,vx_m_s,vy_m_s,radius_m,mass_kg");
  const std::size_t n = cols[0].size();
  if (n < 1) throw ConfigError(where + ": at least 1 grain is needed (got 0)");
  const double sigma = 2 * grain.radius;
  if (boxWidth > model::kMaxBoxDiameters * sigma)
    throw ConfigError(where + ": box_width_m = " + std::to_string(boxWidth) + " is more than 1e6 grain diameters");
  State s(n);
  for (std::size_t i = 0; i < n; ++i) {
    const long k = long(i);
    s.posX()[k] = cols[0][i];
    s.posY()[k] = cols[1][i];
    s.velX()[k] = cols[2][i];
    s.velY()[k] = cols[3][i];
    std::ostringstream out;
    out.precision(6);
    if (cols[4][i] < 0.5 * grain.radius || cols[4][i] > 2 * grain.radius) {
      out << "radius " << cols[4][i] << " m is not within [0.5, 2] x grain.radius = " << grain.radius << " m";
      refuse(lineOf[i], out.str());
    }
    if (!(cols[5][i] > 0)) {
      out << "mass " << cols[5][i] << " kg must be > 0";
      refuse(lineOf[i], out.str());
    }
    if (cols[0][i] < 0 || cols[0][i] > boxWidth || cols[1][i] < 0) {
      out << "grain outside the box (x = " << cols[0][i] << " m, y = " << cols[1][i]
          << " m; the box holds 0 <= x <= " << boxWidth << " m, y >= 0)";
      refuse(lineOf[i], out.str());
    }
  }
  model::Pile probe;
  probe.boxWidth = boxWidth;
  probe.radius = cols[4];
  probe.initial = s;
  {
    // The base row as makePile lays it, to report a defect with its line number first.
    const int last = int(std::ceil(boxWidth / sigma - 1e-9));
    for (int j = 0; j <= last; ++j) probe.baseX.push_back(j * sigma);
  }
  if (const auto d = model::findPileDefect(probe, maxOverlap)) {
    std::ostringstream out;
    out.precision(6);
    using Kind = model::PileDefect::Kind;
    switch (d->kind) {
      case Kind::PairOverlap:
        out << "overlaps the grain on line " << lineOf[d->other] << " (centre distance " << d->distance
            << " m, contact distance " << d->contact << " m, pile.max_initial_overlap allows " << maxOverlap << ")";
        break;
      case Kind::WallOverlap:
        out << "overlaps a side wall (" << d->distance << " m from it, radius " << d->contact
            << " m, pile.max_initial_overlap allows " << maxOverlap << ")";
        break;
      case Kind::BaseOverlap:
        out << "overlaps the base row (centre distance " << d->distance << " m, contact distance " << d->contact
            << " m, pile.max_initial_overlap allows " << maxOverlap << ")";
        break;
      case Kind::NonFinite: out << "non-finite position"; break;
    }
    refuse(lineOf[d->grain], out.str());
  }
  return model::makePile(boxWidth, grain, cols[4], cols[5], s, maxOverlap);
}

model::Pile readStateCsv(const fs::path& path, const GrainParams& grain, double maxOverlap) {
  std::ifstream in(path);
  if (!in) throw ConfigError("pile.initial_state: cannot open " + path.string());
  return readStateCsv(in, path.string(), grain, maxOverlap);
}

void writeExtendedXyz(const fs::path& path, const State& s, const model::System& system, double tiltDeg) {
  writeAtomically(path, [&](std::ostream& out) {
    const double height = 1.0;
    out << s.grainCount << "\n";
    out << "Lattice=\"" << system.boxWidth() << " 0 0 0 " << height << " 0 0 0 1\" pbc=\"F F F\" "
        << "Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1 Time=" << s.time << " tilt_deg=" << tiltDeg
        << "\n";
    for (std::size_t i = 0; i < s.grainCount; ++i) {
      const long k = long(i);
      out << "G " << s.posX()[k] << ' ' << s.posY()[k] << " 0 " << s.velX()[k] << ' ' << s.velY()[k]
          << " 0 " << system.radius()[i] << '\n';
    }
  });
}

}  // namespace grainpile::app
