// Tabulated atmosphere CSV files: both column sets, the shipped example, and every bad-input message (an
// io::InputError naming file:line:column: key, as every input error does, docs/conventions.md).
#include "io/atmosphere_file.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>

#include "engine/atmosphere.hpp"
#include "io/errors.hpp"
#include "tests/support/support.hpp"

namespace breakup::io {
namespace {

/// Half a unit in the last of four printed digits, relative.
double four_digit_tolerance(double printed) {
  return 0.5 * std::pow(10.0, std::floor(std::log10(printed)) - 3.0) / printed;
}

std::filesystem::path write_csv(const std::string& text) {
  return test::write_file(test::fresh_temp_dir("atmosphere_csv") / "atm.csv", text);
}

TEST(AtmosphereCsv, DensityColumnsInAnyOrderWithCommentsAndCrLf) {
  const auto path = write_csv(
      "# provenance line\r\n"
      "temperature_K, altitude_km ,molar_mass_kg_mol,density_kg_m3\r\n"
      "\r\n"
      "240.0, 60, 0.029, 3.0e-4\r\n"
      "# a comment between rows\n"
      "200.0, 80.5, 0.028, +2.0e-5\n");
  const auto rows = load_atmosphere_csv(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].altitude_m, 60e3);
  EXPECT_EQ(rows[0].temperature_K, 240.0);
  EXPECT_EQ(rows[0].molar_mass_kg_mol, 0.029);
  EXPECT_EQ(rows[0].density_kg_m3, 3.0e-4);
  EXPECT_EQ(rows[0].gamma, 1.4);  // documented default without a gamma column
  EXPECT_EQ(rows[1].altitude_m, 80.5e3);
  EXPECT_EQ(rows[1].density_kg_m3, 2.0e-5);
}

TEST(AtmosphereCsv, OptionalGammaColumn) {
  const auto path = write_csv(
      "altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol,gamma\n"
      "100,195.08,5.604e-7,0.0284,1.41\n"
      "120,360,2.222e-8,0.0262,1.45\n");
  const auto rows = load_atmosphere_csv(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].gamma, 1.41);
  EXPECT_EQ(rows[1].gamma, 1.45);
}

TEST(AtmosphereCsv, SpeciesColumnsGiveTheTable8Density) {
  // physics.md §1.2 Table VIII, 100 and 110 km: the row sums are 5.604e-7 and 9.707e-8 kg/m^3.
  const auto path = write_csv(
      "altitude_km,temperature_K,n_N2_m3,n_O_m3,n_O2_m3,n_Ar_m3,n_He_m3\n"
      "100,195.08,9.210e18,4.298e17,2.151e18,9.501e16,1.133e14\n"
      "110,240.00,1.641e18,2.303e17,2.621e17,1.046e16,5.821e13\n");
  const auto rows = load_atmosphere_csv(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_NEAR(rows[0].density_kg_m3 / 5.604e-7, 1.0, four_digit_tolerance(5.604e-7));
  EXPECT_NEAR(rows[1].density_kg_m3 / 9.707e-8, 1.0, four_digit_tolerance(9.707e-8));
  // M = rho N_A / n (physics.md §1.2 constants), gamma mole-weighted (7/5 N2, O2; 5/3 O, Ar, He).
  const double n = 9.210e18 + 4.298e17 + 2.151e18 + 9.501e16 + 1.133e14;
  EXPECT_NEAR(rows[0].molar_mass_kg_mol, rows[0].density_kg_m3 * 6.022169e23 / n, 1e-15);
  EXPECT_NEAR(rows[0].gamma, ((9.210e18 + 2.151e18) * 1.4 + (4.298e17 + 9.501e16 + 1.133e14) * 5.0 / 3.0) / n,
              1e-14);
  EXPECT_EQ(rows[0].temperature_K, 195.08);
}

TEST(AtmosphereCsv, AnySpeciesSubset) {
  // Pure N2 and pure atomic O: their molar masses (physics.md §1.2) and gammas 7/5 and 5/3.
  const auto rows = load_atmosphere_csv(
      write_csv("n_O_m3,altitude_km,temperature_K,n_N2_m3\n0,10,250,1e24\n1e20,20,250,0\n"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[0].molar_mass_kg_mol, 0.0280134);
  EXPECT_DOUBLE_EQ(rows[0].gamma, 1.4);
  EXPECT_DOUBLE_EQ(rows[0].density_kg_m3, 1e24 * 0.0280134 / 6.022169e23);
  EXPECT_DOUBLE_EQ(rows[1].molar_mass_kg_mol, 0.01599939);
  EXPECT_DOUBLE_EQ(rows[1].gamma, 5.0 / 3.0);
}

TEST(AtmosphereCsv, ShippedUssa76CompositionExample) {
  const auto rows = load_atmosphere_csv(test::source_dir() / "configs/atmospheres/ussa76_composition.csv");
  ASSERT_EQ(rows.size(), 10u);
  // Row sums against physics.md §1.2 (Table VIII sums; 300 km: Table I's 1.916e-11, see the file's header).
  const std::array<std::array<double, 2>, 6> expected{{{86e3, 6.959e-6},
                                                       {100e3, 5.604e-7},
                                                       {120e3, 2.222e-8},
                                                       {150e3, 2.076e-9},
                                                       {300e3, 1.916e-11},
                                                       {500e3, 5.216e-13}}};
  const engine::Atmosphere table = engine::Atmosphere::from_table(rows);
  for (const auto& [z_m, density] : expected) {
    EXPECT_NEAR(table.at(z_m).density_kg_m3 / density, 1.0, four_digit_tolerance(density)) << z_m;
  }
  // The tabulated temperatures are USSA-76's (physics.md §1.2 checks): T(100 km) = 195.08 K.
  EXPECT_EQ(table.at(100e3).temperature_K, 195.08);
}

/// Loads `text` as atm.csv and returns the error message ("" when it loads).
std::string error_of(const std::string& text, std::string& file) {
  const auto path = write_csv(text);
  file = path.string();
  try {
    load_atmosphere_csv(path);
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

void expect_error(const std::string& text, const std::string& location_and_key, const std::string& what) {
  std::string file;
  const std::string message = error_of(text, file);
  EXPECT_EQ(message.rfind(file + ":" + location_and_key, 0), 0u) << message;
  EXPECT_NE(message.find(what), std::string::npos) << message;
}

const std::string header = "altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol\n";

TEST(AtmosphereCsvErrors, UnreadableFile) {
  const auto path = test::fresh_temp_dir("atmosphere_csv") / "missing.csv";
  try {
    load_atmosphere_csv(path);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind(path.string() + ": cannot open: ", 0), 0u) << error.what();
  }
}

TEST(AtmosphereCsvErrors, HeaderProblems) {
  expect_error("altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol,pressure_Pa\n",
               "1:59: pressure_Pa: ", "unknown column");
  expect_error("# comment\naltitude_km,temperature_K,density_kg_m3\n",
               "2:1: molar_mass_kg_mol: ", "missing column");
  expect_error("altitude_km,density_kg_m3,molar_mass_kg_mol\n", "1:1: temperature_K: ", "missing column");
  expect_error("altitude_km,temperature_K,altitude_km,density_kg_m3,molar_mass_kg_mol\n",
               "1:27: altitude_km: ", "duplicate column");
  expect_error("altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol,n_O_m3\n",
               "1:59: n_O_m3: ", "cannot be combined");
  expect_error("altitude_km,temperature_K\n", "1:1: ", "no density columns");
  expect_error("altitude_km,,temperature_K\n", "1:13: ", "empty column name");
}

TEST(AtmosphereCsvErrors, ValueProblems) {
  expect_error(header + "60,240,3e-4,0.029\n80,,2e-5,0.028\n", "3:4: temperature_K: ", "missing value");
  expect_error(header + "60,240,3e-4,0.029\n80,200,2e-5\n", "3:12: molar_mass_kg_mol: ", "missing value");
  expect_error(header + "60,240,3e-4,0.029\n80,200,2e-5,0.028,7\n",
               "3:19: ", "more values than the 4 columns");
  expect_error(header + "60,240,abc,0.029\n80,200,2e-5,0.028\n",
               "2:8: density_kg_m3: ", "'abc' is not a finite number");
  expect_error(header + "60,240,3e-4,0.029x\n", "2:13: molar_mass_kg_mol: ", "not a finite number");
  expect_error(header + "60,240,inf,0.029\n", "2:8: density_kg_m3: ", "not a finite number");
  expect_error(header + "60,240,0,0.029\n80,200,2e-5,0.028\n",
               "2:8: density_kg_m3: ", "density must be positive");
  expect_error(header + "60,240,3e-4,0.029\n80,-5,2e-5,0.028\n",
               "3:4: temperature_K: ", "temperature must be positive");
  expect_error(header + "60,240,3e-4,-0.029\n", "2:13: molar_mass_kg_mol: ", "molar mass must be positive");
  expect_error("altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol,gamma\n60,240,3e-4,0.029,1.0\n",
               "2:19: gamma: ", "gamma must be above 1");
  expect_error("altitude_km,temperature_K,n_N2_m3,n_O_m3\n100,195,1e18,-1\n",
               "2:14: n_O_m3: ", "must not be negative");
  expect_error("altitude_km,temperature_K,n_N2_m3,n_O_m3\n100,195,0,0\n", "2:9: ", "sum to zero");
}

TEST(AtmosphereCsvErrors, BadCellNamesItsLineCharacterColumnAndKey) {
  // "  3e-4x" starts at character 8 of line 2, its text at character 10 (io/csv.hpp: the field's text)
  const auto path = write_csv(header + "60,240,  3e-4x,0.029\n80,200,2e-5,0.028\n");
  try {
    load_atmosphere_csv(path);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, path.string());
    EXPECT_EQ(error.line, 2);
    EXPECT_EQ(error.column, 10);
    EXPECT_EQ(error.key, "density_kg_m3");
    EXPECT_EQ(error.message, "'3e-4x' is not a finite number");
    EXPECT_EQ(std::string(error.what()),
              path.string() + ":2:10: density_kg_m3: '3e-4x' is not a finite number");
  }
  // a leading '+' is a sign, not an error
  const auto rows = load_atmosphere_csv(write_csv(header + "+60,240,3e-4,0.029\n80,200,2e-5,+0.028\n"));
  EXPECT_EQ(rows[0].altitude_m, 60e3);
  EXPECT_EQ(rows[1].molar_mass_kg_mol, 0.028);
}

TEST(AtmosphereCsvErrors, RowProblems) {
  expect_error(header + "60,240,3e-4,0.029\n80,200,2e-5,0.028\n80,190,5e-7,0.027\n",
               "4:1: altitude_km: ", "strictly ascending: 80 after 80");
  expect_error(header + "60,240,3e-4,0.029\n 55,200,2e-5,0.028\n",
               "3:2: altitude_km: ", "strictly ascending: 55 after 60");
  expect_error(header + "60,240,3e-4,0.029\n\n# end\n", "2:1: ", "at least 2 data rows are needed, found 1");
  expect_error("# only a comment\n", " ", "empty file: expected a header row");
}

}  // namespace
}  // namespace breakup::io
