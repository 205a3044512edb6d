// shimmy-assemble and shimmy-analyse on model.h5 end to end: the castering wheel's budget
// is printed, model.h5 is written and re-read by analyse, whose continuation finds the
// Routh-Hurwitz Hopf speeds and whose simulation classifies the run; bad model files and a
// redundant joint fail with file:line messages, exit code 1 and no model.h5.
#include "analyse/branch_file.h"
#include "tests/support/stage_runner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace shimmy {
namespace {

using test::StageRun;

class AssembleStage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::fresh_directory(std::string("assemble-") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::ifstream in(std::string(SHIMMY_SOURCE_DIR) + "/data/caster/model.toml");
    std::stringstream s;
    s << in.rdbuf();
    caster = s.str();
  }
  StageRun assemble(const std::string& args) { return test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, args); }
  StageRun analyse(const std::string& args) { return test::run_stage(SHIMMY_ANALYSE_EXE, dir, args); }
  void expect_failure(const std::string& text, const std::vector<std::string>& needles) {
    test::write(dir / "bad.toml", text);
    std::filesystem::remove(dir / "bad.h5");
    const StageRun r = assemble("bad.toml -o bad.h5");
    EXPECT_EQ(r.code, 1) << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.h5"));
  }
  static std::string replace(std::string s, const std::string& from, const std::string& to) {
    const auto pos = s.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    return s.replace(pos, from.size(), to);
  }
  std::filesystem::path dir;
  std::string caster;
};

TEST_F(AssembleStage, CasterModelThroughAssembleAndAnalyse) {
  test::write(dir / "model.toml", caster);
  const StageRun a = assemble("model.toml -o model.h5");
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_NE(a.out.find("= independent states              4"), std::string::npos) << a.out;  // a result: stdout
  const StageRun c = analyse("continue --system model.h5 --set V=1 --parameter V --to 40 -o . -q");
  ASSERT_EQ(c.code, 0) << c.err;
  const analyse::Branch b = analyse::read_branch(dir / "continue.h5", "equilibria");
  std::vector<double> hopf;
  for (const auto& s : b.special)
    if (s.type == analyse::PointType::hopf) hopf.push_back(s.p[0]);
  ASSERT_EQ(hopf.size(), 2u);
  EXPECT_NEAR(hopf[0], 15 - std::sqrt(125.0), 1e-8);
  EXPECT_NEAR(hopf[1], 15 + std::sqrt(125.0), 1e-7);
  // The wheel runs at zero slip on the straight branch, where the slip law's alpha |alpha| is
  // not smooth: l1 measures the rounding of |alpha| (it halved with twice the load), and the
  // table says so beside it.
  std::ifstream points(dir / "continue_special_points.csv");
  int caveats = 0;
  for (std::string row; std::getline(points, row);)
    if (row.find("l1 measures the rounding of |slip| of tire 'wheel'") != std::string::npos) ++caveats;
  EXPECT_EQ(caveats, 2);
  // Inside the Hopf speeds, a start above the wheel's stable limit cycle settles onto it from
  // above, and one near it stays: both are the limit cycle (they had been called "decaying"
  // and "marginal"), as one from the equilibrium's neighbourhood that grows onto it.
  for (const char* start : {"--amplitude 0.02", "--amplitude 0.0083"}) {
    std::filesystem::create_directories(dir / "cycle");
    const StageRun cycle =
        analyse(std::string("simulate --system model.h5 --set V=4.2 --t-end 100 --dt 0.01 ") + start + " -o cycle");
    ASSERT_EQ(cycle.code, 0) << cycle.err;
    EXPECT_NE(cycle.out.find("signal fork.e3: limit cycle"), std::string::npos) << start << ": " << cycle.out;
  }
  const StageRun s = analyse("simulate --system model.h5 --set V=2 --t-end 4 -o . -q");
  ASSERT_EQ(s.code, 0) << s.err;
  std::ifstream csv(dir / "simulate.csv");
  std::string line, last, header;
  std::getline(csv, header);
  EXPECT_EQ(header, "t,fork rotation about z [deg]");  // the yaw angle, not its Euler parameter
  double t0 = 0, yaw0 = 0;
  ASSERT_TRUE(std::getline(csv, line));
  ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf", &t0, &yaw0), 2) << line;
  // The caster rolls straight: the perturbation of 1e-6 (on e3 ~ sin(psi/2)) is a yaw of
  // the order of 2e-6 rad = 1e-4 degrees, not 1e-6.
  EXPECT_GT(std::abs(yaw0), 1e-5) << line;
  EXPECT_LT(std::abs(yaw0), 1e-3) << line;
  int rows = 1;
  while (std::getline(csv, line)) {
    last = line;
    ++rows;
  }
  EXPECT_EQ(last.rfind("# decaying", 0), 0u) << last;
  // --samples bounds what is kept and written (every k-th output); the classification still
  // sees every output, so its verdict and figures are the same to the digit.
  ASSERT_EQ(analyse("simulate --system model.h5 --set V=2 --t-end 4 -o . -q --samples 40").code, 0);
  std::ifstream few(dir / "simulate.csv");
  std::getline(few, header);
  int few_rows = 0;
  std::string few_last;
  while (std::getline(few, line)) {
    few_last = line;
    ++few_rows;
  }
  EXPECT_GT(rows, 200);
  EXPECT_LE(few_rows, 40 + 2);  // the samples, the last output and the verdict line
  EXPECT_GE(few_rows, 20);
  EXPECT_EQ(few_last, last);
  // Parameters bound to a damping or a load take only what those keys take: refused before
  // any work, naming the key (a negative yaw damping used to be continued without a word).
  std::filesystem::create_directories(dir / "neg");
  const StageRun neg = analyse("continue --system model.h5 --set c_yaw=-5 --parameter V --to 40 -o neg -q");
  EXPECT_EQ(neg.code, 1);
  EXPECT_NE(neg.err.find("--set c_yaw=-5: parameter 'c_yaw' = -5 is below the least value it may take, 0"),
            std::string::npos)
      << neg.err;
  EXPECT_NE(neg.err.find("key 'forces.yaw_damper.damping' takes 0 .. 1e+300"), std::string::npos) << neg.err;
  const StageRun to = analyse("continue --system model.h5 --parameter Fz --to -100 -o neg -q");
  EXPECT_EQ(to.code, 1);
  EXPECT_NE(to.err.find("--to -100: parameter 'Fz' = -100 is below"), std::string::npos) << to.err;
  EXPECT_TRUE(std::filesystem::is_empty(dir / "neg"));
  const StageRun e = analyse("equilibrium --system model.h5 -o . -q");
  ASSERT_EQ(e.code, 0) << e.err;
  std::ifstream modes(dir / "equilibrium_modes.csv");
  std::getline(modes, line);
  std::getline(modes, line);
  EXPECT_NE(line.find("fork rotation about z"), std::string::npos) << line;
  // The aligning moment's lag -V/sigma moves no body (its largest motion is round-off, and
  // had named it "fork rotation about z"): named by the tire state it is.
  bool lag = false;
  while (std::getline(modes, line))
    if (line.rfind("2,-20,", 0) == 0) {
      lag = true;
      EXPECT_NE(line.find("wheel.Y (no body motion)"), std::string::npos) << line;
    }
  EXPECT_TRUE(lag) << "no mode at -V/sigma = -20 1/s";
}

TEST_F(AssembleStage, PicturesNameTheirAxesWithTheModelsUnits) {
  test::write(dir / "model.toml", caster);
  ASSERT_EQ(assemble("model.toml -o model.h5 -q").code, 0);
  ASSERT_EQ(analyse("continue --system model.h5 --set V=1 --parameter V --to 40 -o . -q --plot").code, 0);
  ASSERT_EQ(analyse("hopf-curve --system model.h5 --set V=1 --parameter V --to 40 --second c_yaw --second-range 1:60 "
                    "-o . -q --plot")
                .code,
            0);
  for (const char* f : {"continue_diagram.png", "continue_diagram.svg", "continue_eigenvalues.svg",
                        "hopf-curve_curves.png", "hopf-curve_curves.svg"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  // The curve file does not repeat the equilibrium pictures of `continue`.
  EXPECT_FALSE(std::filesystem::exists(dir / "hopf-curve_diagram.png"));
  // Labels as the script drew them, from the units model.h5 declares (data/caster/model.toml).
  auto labels = [&](const char* h5) {
    const std::string cmd = fmt::format("cd '{}' && {} '{}/scripts/shimmy_plot.py' {} --describe > labels.json",
                                        dir.string(), SHIMMY_SYSTEM_PYTHON, SHIMMY_SOURCE_DIR, h5);
    EXPECT_EQ(test::run(cmd), 0) << cmd;
    std::ifstream in(dir / "labels.json");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  const std::string branch = labels("continue.h5");
  for (const char* needle :
       {"\"xlabel\": \"V [m/s]\"", "\"ylabel\": \"rightmost Re(lambda) [1/s]\"", "\"ylabel\": \"its frequency [Hz]\"",
        "Eigenvalue traces: the 4 rightmost", "\"stable\"", "\"unstable\""})
    EXPECT_NE(branch.find(needle), std::string::npos) << needle << " in " << branch;
  const std::string curves = labels("hopf-curve.h5");
  for (const char* needle :
       {"\"xlabel\": \"V [m/s]\"", "\"ylabel\": \"c_yaw [N m s/rad]\"", "\"title\": \"Hopf curves in (V, c_yaw)\""})
    EXPECT_NE(curves.find(needle), std::string::npos) << needle << " in " << curves;
  // One legend entry for the boundary, however many curves (two Hopf points, two directions).
  const auto first = curves.find("\"Hopf curve\"");
  EXPECT_NE(first, std::string::npos) << curves;
  EXPECT_EQ(curves.find("\"Hopf curve\"", first + 1), std::string::npos) << curves;
  for (const char* needle : {"\"stable side\"", "\"unstable side\""})
    EXPECT_NE(curves.find(needle), std::string::npos) << needle << " in " << curves;
  // The shaded sides are the stability of the equilibrium there: points on both sides of
  // the curve (which here leaves through the V bounds, and whose four halves trace one
  // curve twice), each against an equilibrium computed at that point.
  const std::vector<std::pair<double, double>> points = {{10, 5}, {10, 50}, {2, 2}, {30, 30}, {39, 10}, {3, 20}};
  std::string probes;
  for (const auto& [v, c] : points) probes += fmt::format(" --stable-at {},{}", v, c);
  const std::string cmd = fmt::format("cd '{}' && {} '{}/scripts/shimmy_plot.py' hopf-curve.h5{} > sides.txt",
                                      dir.string(), SHIMMY_SYSTEM_PYTHON, SHIMMY_SOURCE_DIR, probes);
  ASSERT_EQ(test::run(cmd), 0) << cmd;
  std::ifstream sides(dir / "sides.txt");
  std::string line;
  int unstable_seen = 0;
  for (const auto& [v, c] : points) {
    ASSERT_TRUE(std::getline(sides, line));
    const StageRun e = analyse(fmt::format("equilibrium --system model.h5 --set V={} --set c_yaw={} -o .", v, c));
    ASSERT_EQ(e.code, 0) << e.err;
    const bool unstable =
        e.err.find(", 0 unstable") == std::string::npos && e.out.find(", 0 unstable") == std::string::npos;
    unstable_seen += unstable ? 1 : 0;
    EXPECT_EQ(line, fmt::format("V={} c_yaw={}: {}", v, c, unstable ? "unstable" : "stable")) << e.out << e.err;
  }
  EXPECT_GT(unstable_seen, 0);
  EXPECT_LT(unstable_seen, static_cast<int>(points.size()));
}

TEST_F(AssembleStage, AnEquilibriumOutsideTheModelsDataStopsWithWhereAndNoOutput) {
  // A yaw spring tabulated for +-0.01 rad under a preload that turns the fork 0.1 rad: the
  // equilibrium lies on the curve's extrapolation, which is not the model. shimmy-analyse
  // stops naming the force element and its table, exit code 1, no output file.
  std::string text = caster;
  text +=
      "\n[forces.centring]\ntype = \"rotational\"\ni = \"pivot_ground\"\nj = \"pivot_fork\"\n"
      "spring_curve = { x = [-0.01, 0.0, 0.01], y = [-10.0, 0.0, 10.0] }\npreload = 100.0\n";
  test::write(dir / "model.toml", text);
  ASSERT_EQ(assemble("model.toml -o model.h5 -q").code, 0);
  std::filesystem::create_directory(dir / "out");
  const StageRun r = analyse("equilibrium --system model.h5 -o out");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("force element 'centring'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("outside its spring curve [-0.01, 0.01]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("model_toml:"), std::string::npos) << r.err;  // file and line of the element
  EXPECT_TRUE(std::filesystem::is_empty(dir / "out"));
}

TEST_F(AssembleStage, BadModelsFailWithFileLineAndNoOutput) {
  expect_failure(replace(caster, "mass = 10.0", "mass = 10.0\nmas = 1.0"), {"bad.toml:", "bodies.fork.mas"});
  expect_failure(replace(caster, "mass = 10.0", "mass = -1.0"), {"bad.toml:", "bodies.fork.mass"});
  expect_failure(replace(caster, "marker = \"contact\"", "marker = \"contakt\""),
                 {"bad.toml:", "tires.wheel.marker", "no marker 'contakt'"});
  expect_failure(replace(caster, "damping = \"c_yaw\"", "damping = \"c_roll\""),
                 {"forces.yaw_damper.damping", "c_roll"});
  expect_failure(caster + "\n[joints.again]\ntype = \"revolute\"\ni = \"pivot_ground\"\nj = \"pivot_fork\"\n",
                 {"redundant constraints", "joint 'again'", "5 of its 5"});
  // Written anyway with --allow-redundant (its count of finite eigenvalues had come out as
  // -6), and refused by analyse naming the joint (it failed in the eigenvalue solver).
  test::write(dir / "redundant.toml",
              caster + "\n[joints.again]\ntype = \"revolute\"\ni = \"pivot_ground\"\nj = \"pivot_fork\"\n");
  const StageRun allowed = assemble("redundant.toml -o redundant.h5 --allow-redundant");
  ASSERT_EQ(allowed.code, 0) << allowed.err;
  const std::string said = allowed.out + allowed.err;
  EXPECT_EQ(said.find("-6 finite"), std::string::npos) << said;
  EXPECT_NE(said.find("4 independent states by the constraints' rank"), std::string::npos) << said;
  std::filesystem::create_directory(dir / "red");
  const StageRun refused = analyse("equilibrium --system redundant.h5 -o red -q");
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.err.find("the joint constraints are redundant at"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("joint 'again'"), std::string::npos) << refused.err;
  EXPECT_TRUE(std::filesystem::is_empty(dir / "red"));
  expect_failure("name = \"x\"\n[bodies", {"bad.toml:2", "TOML syntax error"});
  // A misspelt optional key is named with the key meant, which the list of keys holds
  // (it had listed only the keys the file has).
  expect_failure(replace(caster, "damping = \"c_yaw\"", "dampng = \"c_yaw\""),
                 {"bad.toml:", "unknown key 'forces.yaw_damper.dampng' (did you mean 'forces.yaw_damper.damping'?)",
                  "damper_curve, damper_scale, damping"});
  expect_failure(replace(caster, "gravity =", "gravty ="), {"unknown key 'gravty' (did you mean 'gravity'?)"});
  // Keys that belong to another kind of body, marker or tire: said for what they are.
  expect_failure(replace(caster, "mass = 10.0", "mass = 10.0\nkeep = [1]"),
                 {"bodies.fork.keep", "'keep' is for a flexible body (one with 'modes'); body 'fork' is rigid"});
  expect_failure(replace(caster, "marker = \"contact\"", "marker = \"contact\"\nradial_stiffness = 2e5"),
                 {"tires.wheel.radial_stiffness", "either carries a prescribed 'load' or deflects on"});
  expect_failure(replace(caster, "marker = \"contact\"", "marker = \"contact\"\ncontact_half_length = 0.05"),
                 {"'contact_half_length' is a key of tire model 'string'; this one's model is 'relaxation'"});
  expect_failure(replace(caster, "damping = \"c_yaw\"", "damping = \"c_yaw\"\nfree_length = 1.0"),
                 {"'free_length' is a key of force type 'translational'; this one's type is 'rotational'"});
  // ... and a misspelling of it, near no key of this kind (it had been an unknown key with
  // no hint), while a misspelling near one of this kind's keys still names that one.
  expect_failure(replace(caster, "damping = \"c_yaw\"", "damping = \"c_yaw\"\nfree_lenght = 1.0"),
                 {"bad.toml:",
                  "key 'forces.yaw_damper.free_lenght': unknown (did you mean 'free_length'? a key of force type "
                  "'translational'; this one's type is 'rotational', whose keys are: "});
  // Curves whose spline overflows (they assembled into a model that evaluated to NaN).
  const std::string spring = "\n[forces.spr]\ntype = \"translational\"\ni = \"pivot_ground\"\nj = \"contact\"\n";
  expect_failure(caster + spring + "spring_curve = { x = [0.0, 1e-300, 2e-300], y = [0.0, 1.0, 0.0] }\n",
                 {"bad.toml:", "forces.spr.spring_curve", "points 1 and 2 are too close"});
  expect_failure(caster + spring + "spring_curve = { x = [-1e300, 0.0, 1e300], y = [0.0, 1.0, 0.0] }\n",
                 {"forces.spr.spring_curve", "point 1 is beyond 1e15"});
  // A falling damper curve is a negative damping (refused as `damping = -5` is).
  expect_failure(caster + spring + "damper_curve = { x = [-1.0, 0.0, 1.0], y = [10.0, 0.0, -10.0] }\n",
                 {"forces.spr.damper_curve", "the force falls from 10 to 0", "a negative damping"});
  // Rising points whose spline falls between them (a slope of -0.26 at rate 0: the passive
  // damper had made the model unstable, exit 0); with a point at the bend it rises.
  expect_failure(caster + spring + "damper_curve = { x = [-1.0, -0.05, 0.05, 1.0], y = [-10.0, 0.0, 0.0, 10.0] }\n",
                 {"forces.spr.damper_curve", "the spline through the points falls (slope -0.2", "at rate 0)"});
  // Keys that change nothing: assembled, with a warning each.
  test::write(dir / "noop.toml", caster + spring + "stiffness = 1.0\ndamper_scale = 2.0\n");
  const StageRun noop = assemble("noop.toml -o noop.h5");
  EXPECT_EQ(noop.code, 0) << noop.err;
  EXPECT_NE(noop.err.find("damper_scale scales damper_curve, which force 'spr' does not have"), std::string::npos)
      << noop.err;
  // A spring between coincident markers has no direction: its force is NaN at the start,
  // which analyse names ("no equilibrium ... residual 0 after 0 iterations" before).
  test::write(dir / "coincident.toml", caster +
                                           "\n[forces.spr]\ntype = \"translational\"\ni = \"pivot_ground\"\nj = "
                                           "\"pivot_fork\"\nstiffness = 100.0\n");
  ASSERT_EQ(assemble("coincident.toml -o coincident.h5 -q").code, 0);
  const StageRun nan = analyse("equilibrium --system coincident.h5 -o . -q");
  EXPECT_EQ(nan.code, 1);
  EXPECT_NE(nan.err.find("the model's equations are not finite at its starting state: equation"), std::string::npos)
      << nan.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "equilibrium.h5"));
  // A NUL in a name (it was kept, and the HDF5 strings ended there).
  expect_failure(replace(caster, "name = \"castering wheel\"", "name = \"castering\\u0000wheel\""),
                 {"bad.toml:", "key 'name': contains a NUL character"});
  // A position beyond any gear (it overflowed the kinematics into inf eigenvalues, exit 0),
  // and principal moments no rigid body has.
  expect_failure(replace(caster, "position = [0.1, 0.0, -0.3]", "position = [1e300, 0.0, -0.3]"),
                 {"bad.toml:", "markers.contact.position", "expected -10000 .. 10000"});
  expect_failure(replace(caster, "inertia = [0.5, 0.5, 1.0]", "inertia = [0.1, 0.1, 10.0]"),
                 {"bad.toml:", "bodies.fork.inertia", "each at most the sum of the other two"});
  // A body nothing holds: assembled (free flight is a model), with a warning that names it;
  // the equilibrium then failed naming no body.
  test::write(dir / "floater.toml", caster + "\n[bodies.floater]\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n");
  const StageRun floater = assemble("floater.toml -o floater.h5");
  EXPECT_EQ(floater.code, 0) << floater.err;
  EXPECT_NE(floater.err.find("floater.toml:"), std::string::npos) << floater.err;
  EXPECT_NE(floater.err.find("warning: floater.toml:"), std::string::npos) << "marked as a warning: " << floater.err;
  EXPECT_NE(floater.err.find("body 'floater' is attached to nothing"), std::string::npos) << floater.err;
  // A file of the wrong kind is named for what it is: a part file to shimmy-assemble, a
  // model file to shimmy-analyse (it said "not an HDF5 file").
  test::write(dir / "part.toml", test::good_part());
  const StageRun part = assemble("part.toml -o part.h5");
  EXPECT_EQ(part.code, 1);
  EXPECT_NE(part.err.find("part.toml: a part file (it has [geometry]), not a model file"), std::string::npos)
      << part.err;
  const StageRun toml = analyse("equilibrium --system floater.toml -o . -q");
  EXPECT_EQ(toml.code, 1);
  EXPECT_NE(toml.err.find("--system floater.toml: a TOML file; expected a model.h5 (assemble the model file first"),
            std::string::npos)
      << toml.err;
  test::write(dir / "held.toml", caster);
  const StageRun held = assemble("held.toml -o held.h5");
  EXPECT_EQ(held.code, 0) << held.err;
  EXPECT_EQ(held.err.find("attached to nothing"), std::string::npos) << held.err;
  // An output that is the input: refused, the input kept (the rename replaced it).
  test::write(dir / "same.toml", caster);
  const StageRun same = assemble("same.toml -o same.toml -q");
  EXPECT_EQ(same.code, 1);
  EXPECT_NE(same.err.find("is the input file"), std::string::npos) << same.err;
  {
    std::ifstream in(dir / "same.toml");
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), caster);
  }
  // An empty -o is refused, not read as "no -o" (it wrote ./model.h5).
  const StageRun empty = assemble("same.toml -o \"\" -q");
  EXPECT_EQ(empty.code, 2);
  EXPECT_NE(empty.err.find("--output: an empty value"), std::string::npos) << empty.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "model.h5"));
  ASSERT_EQ(assemble("same.toml -o model.h5 -q").code, 0);
  // analyse's outputs have fixed names in -o: a model named like one of them is refused too.
  std::filesystem::create_directory(dir / "eq");
  std::filesystem::copy_file(dir / "model.h5", dir / "eq" / "equilibrium.h5");
  const auto model_bytes = std::filesystem::file_size(dir / "model.h5");
  const StageRun eq = analyse("equilibrium --system eq/equilibrium.h5 -o eq -q");
  EXPECT_EQ(eq.code, 1);
  EXPECT_NE(eq.err.find("is the input file"), std::string::npos) << eq.err;
  EXPECT_EQ(std::filesystem::file_size(dir / "eq" / "equilibrium.h5"), model_bytes);
  const StageRun r = assemble("missing.toml -o out.h5");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("missing.toml"), std::string::npos) << r.err;
  // A foreign HDF5 file given to analyse as a model.
  test::write(dir / "fake.h5", "not hdf5");
  const StageRun f = analyse("continue --system fake.h5 --parameter V --to 3 -o .");
  EXPECT_EQ(f.code, 1);
  EXPECT_NE(f.err.find("fake.h5"), std::string::npos) << f.err;
}

TEST_F(AssembleStage, ARequestedValueAHairFromTheCurvesStartIsLocated) {
  // c_yaw starts at 20: a requested 19.99999999 landed 5e-10 from the start, and the step
  // after it extrapolated its Jacobian by 1e9 times the difference of the two points'
  // ("Hopf system: the bordered matrix is singular", exit 1).
  test::write(dir / "caster.toml", caster);
  ASSERT_EQ(assemble("caster.toml -o caster.h5 -q").code, 0);
  const StageRun r = analyse(
      "hopf-curve --system caster.h5 --parameter V --to 30 --second c_yaw --second-range 10:30 --at-second "
      "19.99999999,20.00000001 -o . -q");
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<double> found;
  for (const char* name : {"hopf_1", "hopf_2"}) {
    const analyse::Branch b = analyse::read_branch(dir / "hopf-curve.h5", name);
    for (const auto& p : b.p) found.push_back(p[1]);
  }
  for (const double v : {19.99999999, 20.00000001})
    EXPECT_NE(std::find(found.begin(), found.end(), v), found.end()) << v;
}

TEST_F(AssembleStage, AModelTextEditedAfterAssemblyIsRefused) {
  // shimmy-analyse re-reads the model from model.h5's model_toml: an edit there changed the
  // results with nothing to show for it. The text must hash to the recorded model file.
  const std::string python = SHIMMY_SYSTEM_PYTHON;
  if (test::run(python + " -c 'import h5py' 2>/dev/null") != 0) GTEST_SKIP() << "Debian python3-h5py not installed";
  test::write(dir / "model.toml", caster);
  ASSERT_EQ(assemble("model.toml -o model.h5 -q").code, 0);
  std::filesystem::create_directory(dir / "out");
  ASSERT_EQ(analyse("equilibrium --system model.h5 -o out -q").code, 0);
  // The same text, one digit changed, as a fixed-length string as shimmy writes it.
  test::write(dir / "edit.py",
              "import h5py, numpy\nf = h5py.File('model.h5', 'r+')\nt = f['model_toml'][0].replace(b'mass = 10.0', "
              "b'mass = 11.0')\ndel f['model_toml']\nf['model_toml'] = numpy.array([t], dtype='S%d' % len(t))\n"
              "f.close()\n");
  ASSERT_EQ(test::run(fmt::format("cd '{}' && {} edit.py", dir.string(), python)), 0);
  std::filesystem::remove_all(dir / "out");
  std::filesystem::create_directory(dir / "out");
  const StageRun r = analyse("equilibrium --system model.h5 -o out -q");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("model.h5: dataset 'model_toml' is not the model file model.toml it was assembled from"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(std::filesystem::is_empty(dir / "out"));
}

}  // namespace
}  // namespace shimmy
