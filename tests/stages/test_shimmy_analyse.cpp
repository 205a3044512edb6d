// shimmy-analyse end to end: the branch file and CSV it writes read back with the located
// points of a closed-form problem, pictures are drawn, and bad command lines fail with a
// message that names the option, exit code 1 and no output file.
#include "analyse/branch_file.h"
#include "tests/support/stage_runner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace shimmy {
namespace {

using test::StageRun;

class AnalyseStage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::fresh_directory(std::string("analyse-") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  StageRun analyse(const std::string& args) { return test::run_stage(SHIMMY_ANALYSE_EXE, dir, args); }
  void expect_failure(const std::string& args, const std::vector<std::string>& needles, int code = 1) {
    const StageRun r = analyse(args + " -o .");
    EXPECT_EQ(r.code, code) << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      EXPECT_TRUE(name == "out.txt" || name == "err.txt" || name == "foreign.h5" || name == "truncated.h5")
          << "unexpected output " << name;
    }
  }
  std::filesystem::path dir;
};

TEST_F(AnalyseStage, ContinuationWritesBranchFileCsvAndPictures) {
  const StageRun r = analyse("continue --system demo:ab --set B=18 --parameter D --to 0.25 -o . --plot -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const analyse::Branch b = analyse::read_branch(dir / "continue.h5", "equilibria");
  ASSERT_FALSE(b.u.empty());
  EXPECT_NEAR(b.p.back()[0], 0.25, 1e-10);
  int hopf = 0, fold = 0;
  for (const auto& s : b.special) {
    hopf += s.type == analyse::PointType::hopf;
    fold += s.type == analyse::PointType::fold;
    if (s.type == analyse::PointType::fold) {
      // B x1^2 - B x1 + 4 = 0 at B = 18: x1 = 1/3 or 2/3.
      EXPECT_NEAR(std::min(std::abs(s.u[0] - 1.0 / 3), std::abs(s.u[0] - 2.0 / 3)), 0.0, 1e-9);
    }
  }
  EXPECT_EQ(hopf, 2);
  EXPECT_EQ(fold, 2);
  // Stability flags follow the eigenvalues: stable at D = 0.
  EXPECT_EQ(b.unstable.front(), 0);
  std::ifstream csv(dir / "continue_special_points.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "branch,label,type,D,B,beta,omega,frequency_hz,l1,criticality,located,bracket_lo,bracket_hi,note");
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 4);
  for (const char* png : {"continue_diagram.png", "continue_eigenvalues.png"}) {
    ASSERT_TRUE(std::filesystem::exists(dir / png)) << png;
    EXPECT_GT(std::filesystem::file_size(dir / png), 10000u) << png;
  }
}

TEST_F(AnalyseStage, HopfCurveSubcommandFindsBogdanovTakens) {
  const StageRun r =
      analyse("hopf-curve --system demo:ab --set B=14 --parameter D --to 0.2 --second B --second-range 10:25 -o . -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const analyse::Branch b = analyse::read_branch(dir / "hopf-curve.h5", "hopf_2");
  bool bt = false;
  for (const auto& s : b.special)
    if (s.type == analyse::PointType::bogdanov_takens) {
      bt = true;
      EXPECT_NEAR(s.p[1], 64.0 / 3.0, 1e-7);
    }
  EXPECT_TRUE(bt);
}

TEST_F(AnalyseStage, HopfCurvesDoNotDependOnTheNumberOfThreads) {
  const std::string args =
      "hopf-curve --system demo:ab --set B=18 --parameter D --to 0.25 --second B --second-range "
      "10:25 -q -o ";
  std::filesystem::create_directories(dir / "one");
  std::filesystem::create_directories(dir / "two");
  ASSERT_EQ(analyse(args + "one -j 1").code, 0);
  const StageRun r = analyse(args + "two -j 2");
  ASSERT_EQ(r.code, 0) << r.err;
  int curves = 0;
  for (const char* name : {"hopf_1", "hopf_2", "hopf_3", "hopf_4"}) {
    const analyse::Branch a = analyse::read_branch(dir / "one" / "hopf-curve.h5", name);
    const analyse::Branch b = analyse::read_branch(dir / "two" / "hopf-curve.h5", name);
    ASSERT_EQ(a.u.size(), b.u.size()) << name;
    for (std::size_t k = 0; k < a.u.size(); ++k) {
      EXPECT_EQ(a.u[k], b.u[k]) << name << " point " << k;
      EXPECT_EQ(a.p[k], b.p[k]) << name << " point " << k;
    }
    ++curves;
  }
  EXPECT_EQ(curves, 4);
}

TEST_F(AnalyseStage, EquilibriumWritesTheModesTable) {
  const StageRun r = analyse("equilibrium --system demo:pendulum-dae --set mu=0.1 -o . -q");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream csv(dir / "equilibrium_modes.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_EQ(header, "mode,real,imag,frequency_hz,damping_ratio,dominant_state");
  // lambda^2 - ((mu - c0)/m) lambda + g/L = 0: |lambda| = sqrt(g/L), zeta = (c0 - mu)/(2 m sqrt(g/L)).
  double re = 0, im = 0, f = 0, zeta = 0;
  int mode = 0;
  ASSERT_EQ(std::sscanf(row.c_str(), "%d,%lf,%lf,%lf,%lf", &mode, &re, &im, &f, &zeta), 5) << row;
  const double w = std::sqrt(9.81 / 0.8);
  EXPECT_NEAR(f, w / (2 * M_PI), 1e-9);
  EXPECT_NEAR(zeta, (0.3 - 0.1) / (2 * 2.0 * w), 1e-9);
}

TEST_F(AnalyseStage, ResultsGoToStdoutAndDiagnosticsToStderr) {
  const StageRun r = analyse("equilibrium --system demo:lorenz --set rho=0.5 -o .");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("3 finite eigenvalues"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote ./equilibrium_modes.csv"), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find("wrote"), std::string::npos) << r.err;
  // No Hopf point below D = 0.1: a warning, on stderr only.
  const StageRun w =
      analyse("hopf-curve --system demo:ab --set B=14 --parameter D --to 0.1 --second B --second-range 10:25 -o .");
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.err.find("no located Hopf point on the branch"), std::string::npos) << w.err;
  EXPECT_EQ(w.out.find("no located Hopf point"), std::string::npos) << w.out;
}

TEST_F(AnalyseStage, RealModesAreNumberedOnWithoutAFrequency) {
  // Lorenz at the origin with rho = 0.5: three real eigenvalues, -b and
  // (-(s + 1) +- sqrt((s + 1)^2 - 4 s (1 - rho))) / 2.
  const StageRun r = analyse("equilibrium --system demo:lorenz --set rho=0.5 --set sigma=10 --set b=2.5 -o . -q");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream csv(dir / "equilibrium_modes.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "mode,real,imag,frequency_hz,damping_ratio,dominant_state");
  const double d = std::sqrt(121.0 - 40.0 * 0.5);
  const double expected[3] = {(-11.0 + d) / 2, -2.5, (-11.0 - d) / 2};
  int rows = 0;
  for (std::string line; std::getline(csv, line); ++rows) {
    ASSERT_LT(rows, 3) << line;
    int mode = 0;
    double re = 0;
    char rest[64] = {};
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf,0,,,%63s", &mode, &re, rest), 3) << "no empty frequency: " << line;
    EXPECT_EQ(mode, rows + 1);
    EXPECT_NEAR(re, expected[rows], 1e-9 * std::abs(expected[rows]));
  }
  EXPECT_EQ(rows, 3);
}

TEST_F(AnalyseStage, CurvesAreWrittenAsATableToo) {
  ASSERT_EQ(analyse("hopf-curve --system demo:ab --set B=18 --parameter D --to 0.25 --second B --second-range 10:25 "
                    "-o . -q")
                .code,
            0);
  std::ifstream csv(dir / "hopf-curve_points.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "curve,point,D,B,omega,frequency_hz,l1");
  std::map<std::string, analyse::Branch> curves;
  int rows = 0;
  for (std::string line; std::getline(csv, line); ++rows) {
    char name[16] = {};
    int point = 0;
    double dv = 0, bv = 0, w = 0, f = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%15[^,],%d,%lf,%lf,%lf,%lf", name, &point, &dv, &bv, &w, &f), 6) << line;
    if (!curves.count(name)) curves[name] = analyse::read_branch(dir / "hopf-curve.h5", name);
    const analyse::Branch& b = curves[name];
    ASSERT_LT(point, static_cast<int>(b.p.size())) << line;
    EXPECT_NEAR(dv, b.p[point][0], 1e-11 * std::abs(b.p[point][0]) + 1e-14) << line;
    EXPECT_NEAR(bv, b.p[point][1], 1e-11 * b.p[point][1]) << line;
    EXPECT_NEAR(f, w / (2 * M_PI), 1e-11 * w) << line;
  }
  std::size_t total = 0;
  for (const auto& [n, b] : curves) total += b.p.size();
  EXPECT_EQ(curves.size(), 4u);
  EXPECT_EQ(static_cast<std::size_t>(rows), total);
}

TEST_F(AnalyseStage, BadInputsFailWithAClearMessageAndNoOutput) {
  expect_failure("continue --system demo:nope --parameter D --to 1", {"demo:nope", "demo:ab"});
  expect_failure("continue --system demo:ab --parameter Q --to 1", {"unknown parameter 'Q'", "D, B, beta"}, 2);
  expect_failure("hopf-curve --system demo:ab --parameter D --to 0.2 --second betta --second-range 10:30",
                 {"--second betta: unknown parameter 'betta' (did you mean 'beta'?)"}, 2);
  expect_failure("continue --system demo:ab --set B=nan --parameter D --to 1", {"--set B=nan", "finite"}, 2);
  expect_failure("continue --system demo:ab --set B --parameter D --to 1", {"--set B", "NAME=VALUE"}, 2);
  // An unknown name is misuse of the command line as well (it had exited 1).
  expect_failure("continue --system demo:ab --set betta=1 --parameter D --to 1",
                 {"--set betta=1: unknown parameter 'betta' (did you mean 'beta'?)", "D, B, beta"}, 2);
  expect_failure("continue --system demo:brusselator:x --parameter B --to 6", {"demo:brusselator:N"});
  expect_failure("continue --system missing.h5 --parameter D --to 1", {"missing.h5", "no such file"});
  test::write(dir / "foreign.h5", "not an HDF5 file at all");
  expect_failure("continue --system foreign.h5 --parameter D --to 1", {"foreign.h5"});
  expect_failure("hopf-curve --system demo:ab --parameter D --to 0.2 --second B --second-range 9", {"--second-range 9"},
                 2);
  expect_failure("hopf-curve --system demo:ab --parameter D --to 0.2 --second D --second-range 1:2", {"--second D"}, 2);
  expect_failure("hopf-curve --system demo:ab --parameter D --to 0.2 --second B --second-range 10:25 --at-second 12,12",
                 {"--at-second 12: listed twice"}, 2);
  expect_failure("continue --system demo:ab --parameter D --to 0", {"--to 0"});
  // Command-line misuse is exit code 2, whatever finds it (CLI11, or a check of the options
  // that needs no file); a system must be named (it once defaulted to a demo).
  expect_failure("continue --system demo:ab --parameter D", {"--to"}, 2);
  expect_failure("equilibrium", {"--system", "required"}, 2);
  // ... a missing output folder too (it had exited 1, where -o naming a file exited 2).
  const StageRun r = analyse("continue --system demo:ab --parameter D --to 1 -o no/such/dir");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no/such/dir"), std::string::npos) << r.err;
}

TEST_F(AnalyseStage, NumericalOptionsOutsideTheirRangeAreRefusedBeforeAnyWork) {
  // Each of these ran before and gave a wrong or misleading answer with exit code 0 (a
  // "decaying" verdict at --rtol 10, "marginal" after 0 steps, the last of two --set).
  const std::string cont = "continue --system demo:ab --set B=14 --parameter D ";
  expect_failure(cont + "--to 0.2 --step nan", {"--step", "nan: expected a finite number > 0"}, 2);
  expect_failure(cont + "--to 0.2 --min-step 0.1 --max-step 0.01", {"--min-step", "--max-step"}, 2);
  expect_failure(cont + "--to 0.2 --max-step 0", {"--max-step", "0: expected a finite number > 0"}, 2);
  expect_failure(cont + "--to 0.2 --max-points 1", {"--max-points", "1: expected a number from 2 to 1000000"}, 2);
  expect_failure(cont + "--to 1e300", {"--to", "1e12"});
  // A range a hair long: said in the terms of --to (it was "min_step = 1e-08: expected at
  // most max_step", of options the user never gave).
  expect_failure("continue --system demo:ab --set B=14 --set D=0.1 --parameter D --to 0.1000000001",
                 {"--to 0.1000000001: 1e-10 from the start, D = 0.1: expected a range of at least 1e-07"});
  expect_failure("continue --system demo:ab --set B=14 --set B=15 --parameter D --to 0.2", {"--set", "twice"}, 2);
  const std::string sim = "simulate --system demo:ab --set B=14 --set D=0.2 ";
  expect_failure(sim + "--rtol 10", {"--rtol", "from 1e-14 to 0.01"}, 2);
  // Refused before the equilibrium and its modes (it was refused after them), with the
  // name it likely misspells.
  expect_failure(sim + "--signal uu1", {"--signal uu1: no such state; did you mean 'u1'?", "equilibrium_state.csv"});
  expect_failure(sim + "--t-end 1e300", {"--t-end"}, 2);
  expect_failure(sim + "--dt 1e-300", {"--dt"}, 2);
  expect_failure(sim + "--t-end 1e5 --dt 1e-4", {"1e7", "--dt"}, 2);
  // An unknown subcommand or option is named, with the one meant (CLI11 had said "A
  // subcommand is required", and "--parameter is required" of --paramter); a folder for
  // -o that is a file is said to be one.
  expect_failure("equilibria --system demo:ab", {"unknown subcommand 'equilibria' (did you mean 'equilibrium'?)"}, 2);
  // equilibrium has no picture: --plot had drawn nothing, without a word.
  expect_failure("equilibrium --system demo:ab --plot", {"--plot: equilibrium draws no picture"}, 2);
  expect_failure("continue --system demo:ab --paramter D --to 0.2",
                 {"unknown option '--paramter' (did you mean '--parameter'?)"}, 2);
  // An option's value that looks like an option is the value ("-o --out": a folder).
  std::filesystem::create_directory(dir / "--out");
  const StageRun dashes = analyse("equilibrium --system demo:ab -o --out -q");
  EXPECT_EQ(dashes.code, 0) << dashes.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "--out" / "equilibrium.h5"));
  std::filesystem::remove_all(dir / "--out");
  test::write(dir / "out.txt", "");
  const StageRun file = analyse("equilibrium --system demo:ab -o out.txt");
  EXPECT_EQ(file.code, 2);
  EXPECT_NE(file.err.find("--output-dir out.txt: is a file; expected a folder"), std::string::npos) << file.err;
}

TEST_F(AnalyseStage, ASimulationTooCoarseToClassifyIsRefused) {
  // demo:ab at B = 14, D = 0.2 oscillates at 0.29 Hz. Two samples were called
  // "marginal", a quarter-period step aliased the mode: both with exit code 0.
  const std::string sim = "simulate --system demo:ab --set B=14 --set D=0.2 ";
  expect_failure(sim + "--t-end 1 --dt 0.5", {"--dt 0.5 with --t-end 1: 2 intervals; expected at least 10"}, 2);
  expect_failure(sim + "--t-end 100 --dt 1.5", {"--dt 1.5: the perturbed mode", "would be sampled", "alias"});
}

TEST_F(AnalyseStage, NumbersADoubleCannotHoldAndEmptyValuesAreRefusedAsWritten) {
  // 1e400 was read as infinity and called "--to inf", 1e-400 as zero and called "not
  // finite"; `-o ""` wrote into the current folder as if no -o were given.
  const std::string cont = "continue --system demo:ab --set B=14 --parameter D ";
  expect_failure(cont + "--to 1e400", {"--to: 1e400: outside the range of a double"}, 2);
  expect_failure(cont + "--to 0.2 --step 1e-400", {"--step: 1e-400: outside the range of a double"}, 2);
  expect_failure(cont + "--to 0.2x", {"--to: 0.2x: expected a number"}, 2);
  expect_failure("continue --system demo:ab --set B=1e-400 --parameter D --to 0.2",
                 {"--set B=1e-400: parameter 'B': 1e-400: outside the range of a double"}, 2);
  expect_failure("hopf-curve --system demo:ab --parameter D --to 0.2 --second B --second-range 10:1e400",
                 {"--second-range 10:1e400: 1e400: outside the range of a double"}, 2);
  expect_failure(
      "hopf-curve --system demo:ab --parameter D --to 0.2 --second B --second-range 10:25 --at-second 12,1e999",
      {"--at-second: 1e999: outside the range of a double"}, 2);
  const StageRun empty = analyse(cont + "--to 0.2 -o \"\"");
  EXPECT_EQ(empty.code, 2);
  EXPECT_NE(empty.err.find("--output-dir: an empty value"), std::string::npos) << empty.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "continue.h5"));
  // A leading '+' is a number as written.
  const StageRun plus = analyse(cont + "--to +0.2 -o . -q");
  EXPECT_EQ(plus.code, 0) << plus.err;
}

}  // namespace
}  // namespace shimmy
