// H5Dataset::read_rows, the hyperslab read the campaign statistics stream with: every row range of a 1-D and
// a 2-D dataset, contiguous and chunked-compressed, equals the same slice of the whole-dataset read (the
// slow obvious oracle), and out-of-range rows or a wrong buffer size are refused naming the dataset.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "io/hdf5.hpp"
#include "tests/support/support.hpp"

namespace breakup::io {
namespace {

TEST(Hdf5Rows, EveryRowRangeEqualsTheSliceOfTheWholeRead) {
  const auto path = test::fresh_temp_dir("hdf5_rows") / "rows.h5";
  // Storage (io/hdf5.cpp create_dataset): 40000 x 3 doubles in chunks of 256 KiB / 24 B = 10922 rows (4
  // chunks), 40000 x 1 in chunks of 32768 rows (2 chunks), both shuffled + deflated; 40 doubles (320 B, below
  // kH5CompressMinBytes) contiguous.
  constexpr std::size_t kRows = 40000;
  std::vector<double> wide(3 * kRows), narrow(kRows), small(40);
  for (std::size_t i = 0; i < wide.size(); ++i) wide[i] = 0.5 * static_cast<double>(i) - 7.0;
  for (std::size_t i = 0; i < narrow.size(); ++i) narrow[i] = static_cast<double>(i * i % 977);
  for (std::size_t i = 0; i < small.size(); ++i) small[i] = -static_cast<double>(i);
  {
    H5File file = H5File::create(path);
    file.root().write_dataset("wide", wide, {kRows, 3});
    file.root().write_dataset("narrow", narrow, {kRows, 0});
    file.root().write_dataset("small", small, {40, 0});
    file.close();
  }
  const H5File file = H5File::open_read(path);
  struct Case {
    const char* name;
    std::size_t width;
  };
  for (const Case c : {Case{"wide", 3}, Case{"narrow", 1}, Case{"small", 1}}) {
    const H5Dataset dataset = file.root().open_dataset(c.name);
    const std::vector<double> whole = dataset.read_doubles();
    const std::size_t rows = whole.size() / c.width;
    for (const std::size_t first : {std::size_t{0}, std::size_t{1}, rows / 3, rows - 1, rows}) {
      for (const std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{37}, rows}) {
        if (first + count > rows) continue;
        std::vector<double> part(count * c.width, -1.0);
        dataset.read_rows(first, count, part);
        const std::vector<double> expected(
            whole.begin() + static_cast<std::ptrdiff_t>(first * c.width),
            whole.begin() + static_cast<std::ptrdiff_t>((first + count) * c.width));
        EXPECT_EQ(part, expected) << c.name << " " << first << " " << count;
      }
    }
  }
  const H5Dataset wide_set = file.root().open_dataset("wide");
  std::vector<double> buffer(6);
  try {
    wide_set.read_rows(kRows - 1, 2, buffer);
    FAIL() << "no error";
  } catch (const H5Error& error) {
    EXPECT_EQ(error.object, "/wide");
    EXPECT_NE(error.reason.find("rows 39999 .. 40001 of 40000"), std::string::npos) << error.what();
  }
  EXPECT_THROW(wide_set.read_rows(0, 3, buffer), H5Error);  // 9 values do not fit a buffer of 6
}

}  // namespace
}  // namespace breakup::io
