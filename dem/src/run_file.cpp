#include "chutelab/dem/run_file.hpp"

#include <cstdio>
#include <sstream>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/enum_names.hpp"
#include "chutelab/core/error.hpp"

namespace chutelab::dem {
namespace {

std::string snapshot_group(std::size_t index) {
  return "snapshots/" + six_digits(index);
}

std::vector<double> interleave(const std::vector<double>& a, const std::vector<double>& b,
                               const std::vector<double>& c) {
  std::vector<double> out(3 * a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    out[3 * i] = a[i];
    out[3 * i + 1] = b[i];
    out[3 * i + 2] = c[i];
  }
  return out;
}

void split(const std::vector<double>& in, std::vector<double>& a, std::vector<double>& b,
           std::vector<double>& c) {
  const std::size_t n = in.size() / 3;
  a.resize(n);
  b.resize(n);
  c.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = in[3 * i];
    b[i] = in[3 * i + 1];
    c[i] = in[3 * i + 2];
  }
}

void write_species(H5Writer& out, const std::vector<Species>& species) {
  std::vector<double> d, rho;
  std::vector<std::uint8_t> fixed;
  std::string names;
  for (const auto& s : species) {
    d.push_back(s.diameter_m);
    rho.push_back(s.density_kg_m3);
    fixed.push_back(s.fixed ? 1 : 0);
    names += (names.empty() ? "" : "\n") + s.name;
  }
  const std::size_t n = species.size();
  out.write<double>("species/diameter", d, {n}, {"m", "particle diameter per species"});
  out.write<double>("species/density", rho, {n}, {"kg/m3", "material density per species"});
  out.write<std::uint8_t>("species/fixed", fixed, {n}, {"", "1: fixed particles (rough base)"});
  out.set_attribute("species", "names", names);
}

std::vector<Species> read_species(const H5Reader& in) {
  const auto d = in.read<double>("species/diameter", {kAnyExtent});
  const auto rho = in.read<double>("species/density", {static_cast<std::int64_t>(d.size())});
  const auto fixed = in.read<std::uint8_t>("species/fixed", {static_cast<std::int64_t>(d.size())});
  std::stringstream names(in.attribute_string("species", "names"));
  std::vector<Species> out;
  for (std::size_t s = 0; s < d.size(); ++s) {
    Species sp;
    std::getline(names, sp.name);
    sp.diameter_m = d[s];
    sp.density_kg_m3 = rho[s];
    sp.fixed = fixed[s] != 0;
    out.push_back(sp);
  }
  return out;
}

}  // namespace

std::filesystem::path xdmf_path(const std::filesystem::path& run_path) {
  std::filesystem::path p = run_path;
  p.replace_extension(".xmf");
  return p;
}

RunWriter::RunWriter(std::filesystem::path path, const DemCase& dem_case)
    : path_(std::move(path)), out_(path_) {
  out_.write_provenance(dem_case.text);
  out_.set_attribute("/", "format", std::string(kRunFormat));
  out_.set_attribute("/", "dt_s", dem_case.system.dt_s);
  out_.set_attribute("/", "snapshot_interval_s", dem_case.output.snapshot_interval_s);
  out_.set_attribute("/", "double_frame_dt_s", dem_case.output.double_frame_dt_s);
  write_species(out_, dem_case.system.species);
  out_.create_group("snapshots");
}

void RunWriter::write_snapshot(const System& system) {
  const ParticleData& p = system.particles();
  const std::size_t n = p.size();
  const std::string g = snapshot_group(first_index_ + snapshots_.size());
  out_.write<std::int64_t>(g + "/id", p.id, {n}, {"", "stable particle id"});
  out_.write<std::int32_t>(g + "/species", p.species, {n}, {"", "species index (/species)"});
  out_.write<double>(g + "/position", interleave(p.x, p.y, p.z), {n, 3},
                     {"m", "centre, chute frame"});
  out_.write<double>(g + "/velocity", interleave(p.vx, p.vy, p.vz), {n, 3},
                     {"m/s", "velocity in the co-rotating frame"});
  out_.write<double>(g + "/angular_velocity", interleave(p.wx, p.wy, p.wz), {n, 3},
                     {"rad/s", "angular velocity in the co-rotating frame"});
  std::vector<float> radius(n);
  for (std::size_t i = 0; i < n; ++i) {
    radius[i] = static_cast<float>(0.5 * system.config().species[p.species[i]].diameter_m);
  }
  out_.write<float>(g + "/radius", radius, {n}, {"m", "particle radius (for glyphs)"});
  out_.set_attribute(g, "time", system.time());
  out_.set_attribute(g, "step", static_cast<std::int64_t>(system.step_count()));
  snapshots_.push_back({g, system.time(), n});
}

void RunWriter::finish() {
  out_.set_attribute("/", "snapshot_count", static_cast<std::int64_t>(snapshots_.size()));
  out_.finish();
  // The sidecar names the final file, relative, so run and sidecar can move together.
  xmf_.emplace(xdmf_path(path_));
  std::ostream& os = xmf_->stream();
  const std::string h5 = path_.filename().string();
  os << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
     << "  <Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const SnapshotInfo& s : snapshots_) {
    const std::string n = std::to_string(s.particles);
    const auto item = [&](const char* name, const char* dims, const char* type, int precision) {
      std::ostringstream x;
      x << "<DataItem Dimensions=\"" << dims << "\" NumberType=\"" << type << "\" Precision=\""
        << precision << "\" Format=\"HDF\">" << h5 << ":/" << s.group << "/" << name
        << "</DataItem>";
      return x.str();
    };
    const std::string n3 = n + " 3";
    os << "   <Grid Name=\"" << s.group << "\" GridType=\"Uniform\">\n"
       << "    <Time Value=\"" << format_number(s.time) << "\"/>\n"
       << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\"/>\n"
       << "    <Geometry GeometryType=\"XYZ\">" << item("position", n3.c_str(), "Float", 8)
       << "</Geometry>\n"
       << "    <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">"
       << item("velocity", n3.c_str(), "Float", 8) << "</Attribute>\n"
       << "    <Attribute Name=\"angular_velocity\" AttributeType=\"Vector\" Center=\"Node\">"
       << item("angular_velocity", n3.c_str(), "Float", 8) << "</Attribute>\n"
       << "    <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">"
       << item("radius", n.c_str(), "Float", 4) << "</Attribute>\n"
       << "    <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">"
       << item("id", n.c_str(), "Int", 8) << "</Attribute>\n"
       << "    <Attribute Name=\"species\" AttributeType=\"Scalar\" Center=\"Node\">"
       << item("species", n.c_str(), "Int", 4) << "</Attribute>\n"
       << "   </Grid>\n";
  }
  os << "  </Grid>\n </Domain>\n</Xdmf>\n";
  xmf_->finish();
}

void RunWriter::publish() {
  out_.publish();
  xmf_->publish();
}

void RunWriter::write_chute(const ChuteOptions& chute, double rough_diameter_m,
                            const Inflow* inflow, const Outflow* outflow,
                            const OutflowOptions& drain, const FrameOptions& frame) {
  out_.create_group("chute");
  out_.set_attribute("chute", "shape", std::string(enum_to_string(chute.shape)));
  out_.set_attribute("chute", "length_m", chute.length_m);
  out_.set_attribute("chute", "half_width_m", chute.half_width());
  out_.set_attribute("chute", "top_m", chute.top());
  out_.set_attribute("chute", "rough_diameter_m", rough_diameter_m);
  out_.set_attribute("chute", "inclination_rad", frame.inclination_rad);
  out_.set_attribute("chute", "omega_rad_s", frame.omega_rad_s);
  out_.set_attribute("chute", "z_axis_m", frame.z_axis_m);
  const auto series = [&](const std::string& g, const std::vector<std::pair<double, double>>& h,
                          const char* what) {
    std::vector<double> t, m;
    for (const auto& [time, mass] : h) {
      t.push_back(time);
      m.push_back(mass);
    }
    out_.write<double>(g + "/time", t, {t.size()}, {"s", "simulated time"});
    out_.write<double>(g + "/mass", m, {m.size()}, {"kg", what});
  };
  if (inflow) {
    const InflowSlab& slab = inflow->slab();
    const InflowState& st = inflow->state();
    series("chute/inflow", inflow->history(), "mass fed since the start, cumulative");
    out_.set_attribute("chute/inflow", "slab_sites", static_cast<std::int64_t>(slab.sites.size()));
    out_.set_attribute("chute/inflow", "lattice_spacing_m", slab.spacing_m);
    out_.set_attribute("chute/inflow", "speed_m_s", slab.speed_m_s);
    out_.set_attribute("chute/inflow", "period_s", slab.period_s);
    out_.set_attribute("chute/inflow", "inserted", static_cast<std::int64_t>(st.inserted));
    out_.set_attribute("chute/inflow", "skipped_sites", static_cast<std::int64_t>(st.skipped));
  }
  if (outflow) {
    series("chute/outflow", outflow->history(), "mass drained since the start, cumulative");
    const std::vector<ExitRecord>& r = outflow->records();
    const std::size_t n = r.size();
    std::vector<double> t(n), pos(3 * n), vel(3 * n), fall(n), radius(n);
    std::vector<std::int64_t> id(n);
    std::vector<std::int32_t> species(n), spilled(n);
    for (std::size_t k = 0; k < n; ++k) {
      t[k] = r[k].time_s;
      id[k] = r[k].id;
      species[k] = r[k].species;
      spilled[k] = r[k].spilled ? 1 : 0;
      const Vec3 p = r[k].position, v = r[k].velocity;
      for (int a = 0; a < 3; ++a) {
        pos[3 * k + a] = a == 0 ? p.x : a == 1 ? p.y : p.z;
        vel[3 * k + a] = a == 0 ? v.x : a == 1 ? v.y : v.z;
      }
      const BurdenLanding land = burden_landing(p, v, frame, drain.burden_depth_m);
      fall[k] = land.fall_time_s;
      radius[k] = land.radius_m;
    }
    const std::string g = "chute/exits";
    out_.write<double>(g + "/time", t, {n}, {"s", "when the particle was removed"});
    out_.write<std::int64_t>(g + "/id", id, {n}, {"", "particle id"});
    out_.write<std::int32_t>(g + "/species", species, {n}, {"", "species index (/species)"});
    out_.write<double>(g + "/position", pos, {n, 3}, {"m", "centre when removed, chute frame"});
    out_.write<double>(g + "/velocity", vel, {n, 3},
                       {"m/s", "velocity when removed, co-rotating frame"});
    out_.write<std::int32_t>(g + "/spilled", spilled, {n},
                             {"", "1: fell over a side wall, 0: left past the end"});
    out_.write<double>(g + "/landing_radius", radius, {n},
                       {"m", "distance from the rotation axis on the burden surface (eq. 6.7)"});
    out_.write<double>(g + "/fall_time", fall, {n}, {"s", "free fall to the burden (eq. 6.6)"});
    out_.set_attribute(g, "burden_depth_m", drain.burden_depth_m);
  }
}

void write_checkpoint(const std::filesystem::path& path, const System& system,
                      std::size_t next_snapshot, const std::string& case_text,
                      const ChuteCheckpoint* chute) {
  H5Writer out(path);
  write_checkpoint(out, system, next_snapshot, case_text, chute);
  out.commit();
}

void write_checkpoint(H5Writer& out, const System& system, std::size_t next_snapshot,
                      const std::string& case_text, const ChuteCheckpoint* chute) {
  out.write_provenance(case_text);
  out.set_attribute("/", "physics", describe_physics(system.config()));
  out.set_attribute("/", "format", std::string(kCheckpointFormat));
  const ParticleData& p = system.particles();
  const std::size_t n = p.size(), W = system.config().wall_count();
  out.write<std::int64_t>("particles/id", p.id, {n}, {"", "stable particle id, in engine order"});
  out.write<std::int32_t>("particles/species", p.species, {n}, {"", "species index"});
  out.write<double>("particles/position", interleave(p.x, p.y, p.z), {n, 3}, {"m", "centre"});
  out.write<double>("particles/velocity", interleave(p.vx, p.vy, p.vz), {n, 3},
                    {"m/s", "velocity"});
  out.write<double>("particles/angular_velocity", interleave(p.wx, p.wy, p.wz), {n, 3},
                    {"rad/s", "angular velocity"});
  out.write<double>("particles/force", interleave(p.fx, p.fy, p.fz), {n, 3},
                    {"N", "contact force of the last step"});
  out.write<double>("particles/torque", interleave(p.tx, p.ty, p.tz), {n, 3},
                    {"N m", "contact torque of the last step"});
  std::vector<double> ws(3 * p.wall_spring.size());
  for (std::size_t k = 0; k < p.wall_spring.size(); ++k) {
    ws[3 * k] = p.wall_spring[k].x;
    ws[3 * k + 1] = p.wall_spring[k].y;
    ws[3 * k + 2] = p.wall_spring[k].z;
  }
  out.write<double>("particles/wall_spring", ws, {n, W, 3},
                    {"m", "tangential springs with each wall"});
  const auto springs = system.pair_springs();
  std::vector<std::int64_t> pairs;
  std::vector<double> sp;
  for (const auto& s : springs) {
    pairs.push_back(s.id_a);
    pairs.push_back(s.id_b);
    sp.push_back(s.spring.x);
    sp.push_back(s.spring.y);
    sp.push_back(s.spring.z);
  }
  out.write<std::int64_t>("contacts/ids", pairs, {springs.size(), 2},
                          {"", "particle ids a < b in contact"});
  out.write<double>("contacts/spring", sp, {springs.size(), 3},
                    {"m", "tangential spring seen from a"});
  out.set_attribute("/", "time", system.time());
  out.set_attribute("/", "step", static_cast<std::int64_t>(system.step_count()));
  out.set_attribute("/", "next_snapshot", static_cast<std::int64_t>(next_snapshot));
  out.set_attribute("/", "dt_s", system.config().dt_s);
  if (!chute) return;
  out.create_group("chute");
  out.set_attribute("chute", "settings", chute->settings);
  out.set_attribute("chute", "drained_kg", chute->drained_kg);
  if (const auto& f = chute->inflow) {
    out.create_group("chute/inflow");
    out.set_attribute("chute/inflow", "slabs", static_cast<std::int64_t>(f->slabs));
    out.set_attribute("chute/inflow", "inserted", static_cast<std::int64_t>(f->inserted));
    out.set_attribute("chute/inflow", "skipped", static_cast<std::int64_t>(f->skipped));
    out.set_attribute("chute/inflow", "mass_kg", f->mass_kg);
    out.set_attribute("chute/inflow", "next_id", f->next_id);
  }
}

void check_same_settings(const std::string& what, const std::string& written,
                         const std::string& now, const std::string& input) {
  // Line by line: the first setting that differs is the one the message names.
  std::istringstream then(written), case_now(now);
  std::string a, b;
  while (true) {
    const bool more_a = static_cast<bool>(std::getline(then, a));
    const bool more_b = static_cast<bool>(std::getline(case_now, b));
    if (!more_a && !more_b) return;
    if (a != b) {
      throw UserError("the case's " + what + " from the checkpoint's: it was written with " +
                          (more_a ? a : "nothing more") + ", the case has " +
                          (more_b ? b : "nothing more"),
                      input);
    }
  }
}

Checkpoint read_checkpoint(const std::filesystem::path& path, const SystemConfig& config) {
  const H5Reader in(path);
  if (!in.has_attribute("/", "format")) {
    throw UserError("not a chutelab DEM checkpoint", path.string());
  }
  if (const std::string f = in.attribute_string("/", "format"); f != kCheckpointFormat) {
    throw UserError("a checkpoint of another chutelab version ('" + f + "'; this one reads '" +
                        kCheckpointFormat + "')",
                    path.string());
  }
  Checkpoint c;
  c.dt_s = in.attribute_double("/", "dt_s");
  check_same_settings("physics differs", in.attribute_string("/", "physics"),
                      describe_physics(config), path.string());
  ParticleData& p = c.particles;
  p.id = in.read<std::int64_t>("particles/id", {kAnyExtent});
  const auto n = static_cast<std::int64_t>(p.id.size());
  const auto W = static_cast<std::int64_t>(config.wall_count());
  p.species = in.read<std::int32_t>("particles/species", {n});
  for (auto s : p.species) {
    if (s < 0 || s >= static_cast<std::int32_t>(config.species.size())) {
      throw UserError("checkpoint has species the case does not define", path.string());
    }
  }
  split(in.read<double>("particles/position", {n, 3}), p.x, p.y, p.z);
  split(in.read<double>("particles/velocity", {n, 3}), p.vx, p.vy, p.vz);
  split(in.read<double>("particles/angular_velocity", {n, 3}), p.wx, p.wy, p.wz);
  split(in.read<double>("particles/force", {n, 3}), p.fx, p.fy, p.fz);
  split(in.read<double>("particles/torque", {n, 3}), p.tx, p.ty, p.tz);
  const auto ws = in.read<double>("particles/wall_spring", {n, W, 3});
  p.wall_spring.resize(static_cast<std::size_t>(n * W));
  for (std::size_t k = 0; k < p.wall_spring.size(); ++k)
    p.wall_spring[k] = {ws[3 * k], ws[3 * k + 1], ws[3 * k + 2]};
  const auto ids = in.read<std::int64_t>("contacts/ids", {kAnyExtent, 2});
  const auto sp =
      in.read<double>("contacts/spring", {static_cast<std::int64_t>(ids.size() / 2), 3});
  for (std::size_t k = 0; k < ids.size() / 2; ++k) {
    c.springs.push_back({ids[2 * k], ids[2 * k + 1], {sp[3 * k], sp[3 * k + 1], sp[3 * k + 2]}});
  }
  c.time = in.attribute_double("/", "time");
  c.steps = static_cast<std::uint64_t>(in.attribute_int("/", "step"));
  c.next_snapshot = static_cast<std::size_t>(in.attribute_int("/", "next_snapshot"));
  if (in.exists("chute")) {
    ChuteCheckpoint chute;
    chute.settings = in.attribute_string("chute", "settings");
    chute.drained_kg = in.attribute_double("chute", "drained_kg");
    if (in.exists("chute/inflow")) {
      InflowState s;
      s.slabs = static_cast<std::uint64_t>(in.attribute_int("chute/inflow", "slabs"));
      s.inserted = static_cast<std::uint64_t>(in.attribute_int("chute/inflow", "inserted"));
      s.skipped = static_cast<std::uint64_t>(in.attribute_int("chute/inflow", "skipped"));
      s.mass_kg = in.attribute_double("chute/inflow", "mass_kg");
      s.next_id = in.attribute_int("chute/inflow", "next_id");
      chute.inflow = s;
    }
    c.chute = chute;
  }
  return c;
}

RunReader::RunReader(const std::filesystem::path& path) : in_(path) {
  if (!in_.has_attribute("/", "format") || in_.attribute_string("/", "format") != kRunFormat) {
    throw UserError("not a chutelab DEM run file", path.string());
  }
  species_ = read_species(in_);
  for (const auto& name : in_.members("snapshots")) groups_.push_back("snapshots/" + name);
  double_frame_dt_s_ = in_.attribute_double("/", "double_frame_dt_s");
  dt_s_ = in_.attribute_double("/", "dt_s");
}

double RunReader::time(std::size_t index) const {
  CHUTELAB_ASSERT(index < groups_.size());
  return in_.attribute_double(groups_[index], "time");
}

Snapshot RunReader::read(std::size_t index) const {
  CHUTELAB_ASSERT(index < groups_.size());
  const std::string& g = groups_[index];
  Snapshot s;
  s.time = in_.attribute_double(g, "time");
  s.step = static_cast<std::uint64_t>(in_.attribute_int(g, "step"));
  s.id = in_.read<std::int64_t>(g + "/id", {kAnyExtent});
  const auto n = static_cast<std::int64_t>(s.id.size());
  s.species = in_.read<std::int32_t>(g + "/species", {n});
  for (const std::int32_t sp : s.species) {
    if (sp < 0 || sp >= static_cast<std::int32_t>(species_.size())) {
      throw UserError(g + " has species index " + std::to_string(sp) + " of " +
                          std::to_string(species_.size()) + " species",
                      in_.path().string());
    }
  }
  s.position = in_.read<double>(g + "/position", {n, 3});
  s.velocity = in_.read<double>(g + "/velocity", {n, 3});
  s.angular_velocity = in_.read<double>(g + "/angular_velocity", {n, 3});
  return s;
}

}  // namespace chutelab::dem
