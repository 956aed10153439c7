// `agglo predict` end to end: outputs, conservation, and exit status 2 with a message naming the
// option for every bad value.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_program.hpp"

using agglo::test::fresh_directory;
using agglo::test::run_agglo;
using agglo::test::read_json;

namespace {
}  // namespace

TEST(PredictCli, DefaultRunWritesEveryOutput) {
  const auto dir = fresh_directory("predict_default");
  const auto r = run_agglo("predict", "--out", dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"size_distribution.csv", "moments.csv", "rates.csv", "summary.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "temporary file left: " << e.path();
  const auto s = read_json(dir / "summary.json");
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_NEAR(s["derived"]["stokes"].get<double>(), 5.8, 1e-9);
  EXPECT_NEAR(s["derived"]["adhesion"].get<double>(), 6.4, 1e-9);
  EXPECT_NEAR(s["derived"]["kernel_ratio_gamma11_over_gamma0"].get<double>(), 11.1, 1e-12);
  EXPECT_LT(s["solver"]["mass_error"].get<double>(), 1e-10);
  EXPECT_GT(s["final"]["mean_size"].get<double>(), 1.0);
  EXPECT_TRUE(s.contains("version"));
  EXPECT_TRUE(s["configuration"]["options"].contains("kernel"));
  EXPECT_NEAR(s["resolved_inputs"]["t_end"].get<double>(), 40.0, 0.0);
  EXPECT_NE(r.output.find("breakage fraction Psi"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(PredictCli, ConstantKernelMatchesSmoluchowski) {
  // Gamma = K, p_S = 1, no breakage: M0(t) = n0/(1 + K n0 t/2).
  const auto dir = fresh_directory("predict_constant");
  const auto r = run_agglo("predict", "--kernel", "constant", "--kernel-scale", "0.5", "--n0", "2", "--sticking-probability", "1",
                           "--breakage", "none", "--t-end", "4", "--output-interval", "1", "--max-size", "4096", "--rtol", "1e-9",
                           "--quiet", "--out", dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(dir / "moments.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,M0,M1,M2,mean_size,mass_mean_size,lost_mass");
  int rows = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    double t, m0, m1;
    char c;
    ss >> t >> c >> m0 >> c >> m1;
    EXPECT_NEAR(m0, 2.0 / (1.0 + 0.5 * 2.0 * t / 2.0), 1e-7) << "t = " << t;
    EXPECT_NEAR(m1, 2.0, 1e-10);
    ++rows;
  }
  EXPECT_EQ(rows, 5);
  std::filesystem::remove_all(dir);
}

TEST(PredictCli, ConfigFileAndCommandLine) {
  const auto dir = fresh_directory("predict_config");
  std::filesystem::create_directories(dir);
  {
    std::ofstream ini(dir / "case.ini");
    ini << "# a case file\nstokes = 2.9\nadhesion = 1.3\nt-end = 2\nmax-size = 256\n";
  }
  const auto r = run_agglo("predict", "--config", (dir / "case.ini").string(), "--t-end", "1", "--quiet", "--out", (dir / "o").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto s = read_json(dir / "o" / "summary.json");
  EXPECT_NEAR(s["derived"]["stokes"].get<double>(), 2.9, 1e-9);
  EXPECT_NEAR(s["final"]["time"].get<double>(), 1.0, 1e-12);  // command line wins
  EXPECT_EQ(s["configuration"]["options"]["t-end"]["source"], "given");
  std::filesystem::remove_all(dir);
}

TEST(PredictCli, SiUnitsGiveTheSamePhysics) {
  const auto a = fresh_directory("predict_si_a"), b = fresh_directory("predict_si_b");
  ASSERT_EQ(run_agglo("predict", "--t-end", "5", "--quiet", "--out", a.string()).status, 0);
  // r = 10 um, eps = 1.05e4 m^2/s^3, nu = 1e-5 m^2/s, u' = 2.8 m/s, t = 5e-4 s, n0 in 1/m^3.
  const double n0 = 40000.0 / std::pow(2 * M_PI, 3) * 1e9;
  const auto r = run_agglo("predict", "--units", "si", "--radius", "1e-5", "--viscosity", "1e-5", "--dissipation", "1.05e4",
                           "--u-rms", "2.8", "--t-end", "5e-4", "--output-interval", "1e-4", "--n0", std::to_string(n0),
                           "--quiet", "--out", b.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto sa = read_json(a / "summary.json"), sb = read_json(b / "summary.json");
  EXPECT_NEAR(sa["final"]["mean_size"].get<double>(), sb["final"]["mean_size"].get<double>(), 1e-6);
  EXPECT_NEAR(sa["derived"]["impact_adhesion"].get<double>(), sb["derived"]["impact_adhesion"].get<double>(), 1e-9);
  // summary.json is dimensionless in both; the CSV files follow --units.
  EXPECT_NEAR(sb["final"]["time"].get<double>(), 5.0, 1e-12);
  std::ifstream moments(b / "moments.csv");
  std::string line, last;
  while (std::getline(moments, line)) last = line;
  std::stringstream ss(last);
  double t, m0, m1;
  char c;
  ss >> t >> c >> m0 >> c >> m1;
  EXPECT_NEAR(t, 5e-4, 1e-15);
  EXPECT_NEAR(m1, n0, 1e-9 * n0);  // primary particles per m^3

  // --units si without physical inputs uses the paper's flow and particles, not their numbers read as SI.
  const auto d = fresh_directory("predict_si_defaults");
  ASSERT_EQ(run_agglo("predict", "--units", "si", "--quiet", "--out", d.string()).status, 0);
  const auto sd = read_json(d / "summary.json");
  EXPECT_NEAR(sd["derived"]["kolmogorov_time"].get<double>(), std::sqrt(0.001 / 0.0105), 1e-12);
  EXPECT_GT(sd["final"]["mean_size"].get<double>(), 1.0);  // the 40 T0 default, not 40 s
  std::filesystem::remove_all(d);
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

TEST(PredictCli, StandardKernelsAndSumsInBothUnitSystems) {
  // Gamma(1,1) of brownian+turbulent is that of turbulent plus 8 k_B T/(3 mu): at 300 K and
  // mu = rho_f nu = 1e-5 Pa s, 8 * 1.380649e-23 * 300 / 3e-5 = 1.104519e-15 m^3/s
  // = 1.104519e-15 / (L0^3/T0 = 1e-5 m^3/s) = 1.104519e-10 L0^3/T0 (by hand).
  const auto a = fresh_directory("predict_turbulent"), b = fresh_directory("predict_brownian_turbulent");
  ASSERT_EQ(run_agglo("predict", "--t-end", "1", "--quiet", "--out", a.string()).status, 0);
  const auto r = run_agglo("predict", "--kernel", "brownian+turbulent", "--temperature", "300", "--t-end", "1", "--quiet", "--out",
                           b.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto sa = read_json(a / "summary.json"), sb = read_json(b / "summary.json");
  EXPECT_NEAR(sb["derived"]["gamma_11"].get<double>() - sa["derived"]["gamma_11"].get<double>(), 1.104519e-10, 1e-15);
  EXPECT_EQ(sb["resolved_inputs"]["kernel"], "brownian+turbulent");
  // Laminar shear in SI: Gamma(1,1) = (4/3) G (2 r_p)^3 = (4/3) 1000 (2e-5)^3 m^3/s = 1.0667e-11 m^3/s
  // = 1.0667e-6 L0^3/T0 (summary.json is dimensionless).
  const auto c = fresh_directory("predict_shear_si");
  const auto rs = run_agglo("predict", "--units", "si", "--kernel", "shear", "--shear-rate", "1000", "--radius", "1e-5",
                            "--t-end", "1e-4", "--quiet", "--out", c.string());
  ASSERT_EQ(rs.status, 0) << rs.output;
  const auto sc = read_json(c / "summary.json");
  EXPECT_NEAR(sc["derived"]["gamma_11"].get<double>(), 4.0 / 3.0 * 1000.0 * 8e-15 / 1e-5, 1e-15);
  EXPECT_NEAR(sc["resolved_inputs"]["shear_rate"].get<double>(), 0.1, 1e-15);  // 1000 1/s = 0.1 1/T0
  // Differential sedimentation runs (equal sizes do not collide: Gamma(1,1) = 0) and conserves mass.
  const auto d = fresh_directory("predict_sedimentation");
  const auto rd = run_agglo("predict", "--kernel", "sedimentation+turbulent", "--t-end", "5", "--quiet", "--out", d.string());
  ASSERT_EQ(rd.status, 0) << rd.output;
  const auto sd = read_json(d / "summary.json");
  EXPECT_LT(sd["solver"]["mass_error"].get<double>(), 1e-12);
  for (const auto& dir : {a, b, c, d}) std::filesystem::remove_all(dir);
}

TEST(PredictCli, FluidDensityEntersTheDynamicViscosity) {
  // mu = rho_f nu: at a given particle density, doubling rho_f halves St = 2 rho_p r_p^2/(9 mu tau_k)
  // and the shear bond number N = F_C/(6 pi mu r_p^2 G_eff).
  const auto a = fresh_directory("predict_rhof1"), b = fresh_directory("predict_rhof2");
  ASSERT_EQ(run_agglo("predict", "--density", "100", "--t-end", "0.5", "--quiet", "--out", a.string()).status, 0);
  ASSERT_EQ(run_agglo("predict", "--density", "100", "--fluid-density", "2", "--t-end", "0.5", "--quiet", "--out", b.string()).status, 0);
  const auto sa = read_json(a / "summary.json"), sb = read_json(b / "summary.json");
  EXPECT_NEAR(sb["derived"]["stokes"].get<double>(), 0.5 * sa["derived"]["stokes"].get<double>(), 1e-12);
  EXPECT_NEAR(sb["derived"]["shear_bond_number"].get<double>(), 0.5 * sa["derived"]["shear_bond_number"].get<double>(), 1e-9);
  EXPECT_EQ(sb["resolved_inputs"]["fluid_density"].get<double>(), 2.0);
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

TEST(PredictCli, AMillionTrackedSizesGiveTheSameResultAsOneThousand) {
  // The distribution occupies ~60 sizes: --max-size only moves the truncation, which is never reached.
  const auto a = fresh_directory("predict_n1024"), b = fresh_directory("predict_n1e6");
  ASSERT_EQ(run_agglo("predict", "--quiet", "--out", a.string()).status, 0);
  ASSERT_EQ(run_agglo("predict", "--max-size", "1000000", "--quiet", "--out", b.string()).status, 0);
  EXPECT_EQ(agglo::test::read_text(a / "size_distribution.csv"), agglo::test::read_text(b / "size_distribution.csv"));
  EXPECT_EQ(agglo::test::read_text(a / "moments.csv"), agglo::test::read_text(b / "moments.csv"));
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

TEST(PredictCli, AdhesionOutsideTheFitIsAClearError) {
  const auto r = run_agglo("predict", "--adhesion", "20", "--quiet", "--out", fresh_directory("predict_ad20").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("Ad < 13"), std::string::npos) << r.output;
  // With the breakage fraction given, the same case runs.
  const auto ok = run_agglo("predict", "--adhesion", "20", "--breakage-fraction", "0.01", "--t-end", "1", "--quiet", "--out",
                            fresh_directory("predict_ad20b").string());
  EXPECT_EQ(ok.status, 0) << ok.output;
}

TEST(PredictCli, InitialFileAndAlternativeSolversAgree) {
  const auto dir = fresh_directory("predict_initial");
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "initial.csv");
    f << "A,n\n1,100\n2,20\n5,4\n";
  }
  auto final_of = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args{"predict", "--initial", (dir / "initial.csv").string(), "--t-end", "20", "--max-size", "512",
                                  "--rtol", "1e-8", "--breakage", "empirical", "--shear-breakage", "on", "--quiet",
                                  "--out", (dir / name).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = agglo::test::run_agglo_arguments(args);
    EXPECT_EQ(r.status, 0) << r.output;
    return read_json(dir / name / "summary.json");
  };
  const auto a = final_of("fft", {});
  const auto b = final_of("direct", {"--aggregation", "direct"});
  const auto c = final_of("rk8pd", {"--scheme", "rk8pd"});
  // M1 = 100 + 40 + 20 = 160 primary particles per volume, conserved.
  EXPECT_NEAR(a["final"]["m1"].get<double>() + a["final"]["lost_mass"].get<double>(), 160.0, 1e-9);
  EXPECT_NEAR(a["final"]["m0"].get<double>(), b["final"]["m0"].get<double>(), 1e-9);
  EXPECT_NEAR(a["final"]["m0"].get<double>(), c["final"]["m0"].get<double>(), 1e-6);
  EXPECT_GT(a["initial"]["breakage_rate"].get<double>(), 0.0);
  std::filesystem::remove_all(dir);
}

// --calibration: the paper's fits by default, the built-in campaign calibration, or a file; the
// laws a calibration leaves to the paper are named in summary.json and on stdout.
TEST(PredictCli, CalibrationChoices) {
  const auto dir = fresh_directory("predict_calibration");
  auto run = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args{"predict", "--t-end", "5", "--out", (dir / name).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = agglo::test::run_agglo_arguments(args);
    EXPECT_EQ(r.status, 0) << r.output;
    return std::make_pair(read_json(dir / name / "summary.json"), r.output);
  };
  const auto [by_default, out_default] = run("default", {});
  const auto [paper, out_paper] = run("paper", {"--calibration", "paper"});
  EXPECT_EQ(by_default["calibration"]["name"], "paper");
  EXPECT_EQ(paper["final"]["m0"], by_default["final"]["m0"]);
  const auto [campaign, out_campaign] = run("campaign", {"--calibration", "campaign"});
  EXPECT_EQ(campaign["calibration"]["name"], "campaign");
  EXPECT_FALSE(campaign["calibration"]["runs"].empty());
  EXPECT_TRUE(campaign["calibration"]["provenance"].contains("created_utc"));
  for (const auto& block : campaign["calibration"]["defaulted"]) {
    bool listed = false;
    for (const auto& why : campaign["calibration"]["left_to_paper"])
      listed = listed || why.get<std::string>().rfind(block.get<std::string>() + ":", 0) == 0;
    EXPECT_TRUE(listed) << block;
    EXPECT_NE(out_campaign.find("the paper's value kept for " + block.get<std::string>()), std::string::npos) << out_campaign;
  }
  const std::string file = (dir / "cal.json").string();
  std::ofstream(file) << R"({"format": "agglo-calibration", "format_version": 1, "collision_kernel":
                              {"stokes": [1, 10], "gamma11_over_gamma0": [5.55, 5.55]}})";
  const auto [from_file, out_file] = run("file", {"--calibration", file});
  EXPECT_EQ(from_file["calibration"]["name"], file);
  EXPECT_NEAR(from_file["derived"]["kernel_ratio_gamma11_over_gamma0"].get<double>(), 5.55, 1e-12);
  EXPECT_NEAR(paper["derived"]["kernel_ratio_gamma11_over_gamma0"].get<double>(), 11.1, 1e-12);
  std::filesystem::remove_all(dir);
}

TEST(PredictCli, UnknownCalibrationKeywordExitsWith2) {
  const auto dir = fresh_directory("predict_calibration_bad");
  const auto r = run_agglo("predict", "--calibration", "campain", "--out", dir.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--calibration = campain"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("allowed: paper, campaign or the path of a calibration.json"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "summary.json"));
}

struct BadOption {
  std::vector<std::string> args;
  std::string must_mention;
};

class PredictBadInput : public ::testing::TestWithParam<BadOption> {};

TEST_P(PredictBadInput, ExitsWithStatus2NamingTheOption) {
  const auto& p = GetParam();
  std::vector<std::string> args{"predict", "--quiet", "--out", fresh_directory("predict_bad").string()};
  args.insert(args.end(), p.args.begin(), p.args.end());
  const auto r = agglo::test::run_agglo_arguments(args);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(p.must_mention), std::string::npos) << "message does not name " << p.must_mention << ": " << r.output;
}

TEST(PredictCli, MalformedFilesExitWith2NamingThem) {
  const auto dir = fresh_directory("predict_malformed");
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--calibration", write("c1.json", "{\"format\": 5}")}, "c1.json"},
      {{"--calibration", write("c2.json", "{\"format\": \"agglo-calibration\", \"format_version\": \"1\"}")}, "format_version"},
      {{"--calibration", write("c3.json", "{\"format\": \"agglo-calibration\", \"format_version\": 1, "
                                          "\"mean_impact_velocity\": {\"stokes\": [], \"vbar_over_urms\": []}}")}, "c3.json"},
      {{"--calibration", write("c4.json", "{\"format\": \"agglo-calibration\", \"format_version\": 1, "
                                          "\"doublet_breakage\": {\"prefactor\": -3}}")}, "prefactor"},
      {{"--calibration", write("c5.json", "not json")}, "--calibration"},
      {{"--initial", write("i1.csv", "A,n\n1,2,3\n")}, "--initial"},
      {{"--initial", write("i2.csv", "A,n\n1,2\n1,3\n")}, "twice"},
      {{"--initial", write("i3.csv", "size,count\n1,2\n")}, "--initial"},
      {{"--impact-pdf-file", write("p1.csv", "v_lo,v_hi\n0,1\n")}, "--impact-pdf-file"},
      {{"--t-end", "100", "--output-interval", "1e-4"}, "--output-interval"},
  };
  for (const auto& [args, mention] : cases) {
    std::vector<std::string> all{"predict", "--quiet", "--out", (dir / "out").string()};
    all.insert(all.end(), args.begin(), args.end());
    const auto r = agglo::test::run_agglo_arguments(all);
    EXPECT_EQ(r.status, 2) << args.back() << ": " << r.output;
    EXPECT_NE(r.output.find(mention), std::string::npos) << "does not name " << mention << ": " << r.output;
  }
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    EveryOption, PredictBadInput,
    ::testing::Values(
        BadOption{{"--viscosity", "-1"}, "--viscosity"}, BadOption{{"--viscosity", "abc"}, "viscosity"},
        BadOption{{"--dissipation", "0"}, "--dissipation"}, BadOption{{"--u-rms", "-0.2"}, "--u-rms"},
        BadOption{{"--radius", "-0.01"}, "--radius"}, BadOption{{"--density", "0"}, "--density"},
        BadOption{{"--surface-energy", "-1"}, "--surface-energy"}, BadOption{{"--stokes", "-2"}, "--stokes"},
        BadOption{{"--adhesion", "-1"}, "--adhesion"}, BadOption{{"--density", "50", "--stokes", "2"}, "--stokes"},
        BadOption{{"--surface-energy", "1", "--adhesion", "2"}, "--adhesion"},
        BadOption{{"--fractal-dimension", "4"}, "--fractal-dimension"}, BadOption{{"--fractal-prefactor", "0"}, "--fractal-prefactor"},
        BadOption{{"--kernel", "brownian+bogus"}, "--kernel"}, BadOption{{"--kernel", "turbulent+turbulent"}, "--kernel"},
        BadOption{{"--kernel-scale", "-1"}, "--kernel-scale"},
        BadOption{{"--temperature", "300"}, "--temperature"}, BadOption{{"--kernel", "brownian", "--temperature", "-3"}, "--temperature"},
        BadOption{{"--kernel", "shear", "--shear-rate", "0"}, "--shear-rate"}, BadOption{{"--shear-rate", "2"}, "--shear-rate"},
        BadOption{{"--kernel", "sedimentation", "--gravity", "-9.8"}, "--gravity"}, BadOption{{"--gravity", "9.8"}, "--gravity"},
        BadOption{{"--fluid-density", "0"}, "--fluid-density"},
        BadOption{{"--kernel", "sedimentation", "--fractal-dimension", "2.5", "--fractal-prefactor", "0.2"}, "not monotone"},
        BadOption{{"--kernel-ratio", "0"}, "--kernel-ratio"}, BadOption{{"--mean-impact-velocity", "-1"}, "--mean-impact-velocity"},
        BadOption{{"--impact-pdf", "maxwell"}, "--impact-pdf"}, BadOption{{"--impact-pdf-file", "/no/such.csv"}, "/no/such.csv"},
        BadOption{{"--sticking-probability", "1.5"}, "--sticking-probability"},
        BadOption{{"--breakage-fraction", "-0.1"}, "--breakage-fraction"}, BadOption{{"--breakage", "sometimes"}, "--breakage"},
        BadOption{{"--breakage-scale", "-1"}, "--breakage-scale"}, BadOption{{"--breakage", "linear"}, "--breakage-scale"},
        BadOption{{"--shear-breakage", "maybe"}, "--shear-breakage"},
        BadOption{{"--effective-shear-rate", "0"}, "--effective-shear-rate"}, BadOption{{"--fragments", "dust"}, "--fragments"},
        BadOption{{"--calibration", "/no/such/calibration.json"}, "--calibration"}, BadOption{{"--n0", "-5"}, "--n0"},
        BadOption{{"--initial", "/no/such/initial.csv"}, "--initial"}, BadOption{{"--max-size", "1"}, "--max-size"},
        BadOption{{"--max-size", "2.5"}, "max-size"}, BadOption{{"--t-end", "0"}, "--t-end"},
        BadOption{{"--output-interval", "-1"}, "--output-interval"}, BadOption{{"--t-end", "1", "--output-interval", "2"}, "--output-interval"},
        BadOption{{"--rtol", "2"}, "--rtol"}, BadOption{{"--atol", "0"}, "--atol"}, BadOption{{"--aggregation", "magic"}, "--aggregation"},
        BadOption{{"--scheme", "euler"}, "--scheme"}, BadOption{{"--kernel-scale", "2"}, "--kernel-scale"},
        BadOption{{"--kernel", "constant", "--kernel-ratio", "3"}, "--kernel-ratio"},
        BadOption{{"--breakage", "none", "--breakage-fraction", "0.1"}, "--breakage-fraction"}, BadOption{{"--units", "imperial"}, "--units"},
        BadOption{{"--no-such-option", "1"}, "no-such-option"}, BadOption{{"--config", "/no/such/file.ini"}, "--config"}),
    [](const ::testing::TestParamInfo<BadOption>& info) {  // readable test names: index + the options
      std::string name = std::to_string(info.index);
      for (const auto& a : info.param.args)
        for (char c : a) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return name;
    });
