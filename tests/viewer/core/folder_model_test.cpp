#include <doctest/doctest.h>

#include "core/folder_model.hpp"
#include "viewer/core/viewer_test_data.hpp"

namespace fs = std::filesystem;
using surfrec::viewer::FolderModel;

TEST_CASE("folder model: opens a sequence, selects and switches frames") {
  const fs::path dir = surfrec::test::make_sequence("viewer_folder_open", 3);
  FolderModel model;
  CHECK_FALSE(model.is_open());
  REQUIRE(model.open(dir));
  CHECK(model.frame_count() == 3);
  CHECK(model.sequence().pattern == "ParticleData_Fluid_{}.bgeo");
  REQUIRE(model.selected());
  CHECK(model.selected()->number == 1);

  CHECK(model.select_number(3));
  CHECK(model.selected()->number == 3);
  CHECK(model.selected()->path.filename() == "ParticleData_Fluid_3.bgeo");
  CHECK(model.step(-1));
  CHECK(model.selected()->number == 2);
  CHECK(model.step(10));  // clamped to the last frame
  CHECK(model.selected()->number == 3);
  CHECK(model.summary().find("3 frames") != std::string::npos);
}

TEST_CASE("folder model: a missing frame or folder is an error and keeps the selection") {
  const fs::path dir = surfrec::test::make_sequence("viewer_folder_errors", 2);
  FolderModel model;
  CHECK_FALSE(model.select_number(1));  // nothing open yet
  CHECK(model.error().find("no folder") != std::string::npos);
  REQUIRE(model.open(dir));
  REQUIRE(model.select_number(2));

  CHECK_FALSE(model.select_number(7));
  CHECK(model.error().find("frame 7") != std::string::npos);
  CHECK(model.error().find("1-2") != std::string::npos);
  CHECK(model.selected()->number == 2);

  CHECK_FALSE(model.open(dir / "does_not_exist"));
  CHECK(model.error().find("does_not_exist") != std::string::npos);
  CHECK(model.folder() == fs::absolute(dir).lexically_normal());
  CHECK(model.frame_count() == 2);

  const fs::path empty = surfrec::test::scratch_dir("viewer_folder_empty");
  CHECK_FALSE(model.open(empty));
  CHECK_FALSE(model.error().empty());
}

TEST_CASE("folder model: refresh picks up new frames and keeps the selected one") {
  const fs::path dir = surfrec::test::make_sequence("viewer_folder_refresh", 2);
  FolderModel model;
  REQUIRE(model.open(dir));
  REQUIRE(model.select_number(2));
  fs::copy_file(dir / "ParticleData_Fluid_2.bgeo", dir / "ParticleData_Fluid_3.bgeo");
  REQUIRE(model.refresh());
  CHECK(model.frame_count() == 3);
  CHECK(model.selected()->number == 2);
}

TEST_CASE("directory listing: sub-folders sorted, hidden ones left out, frames counted") {
  const fs::path root = surfrec::test::scratch_dir("viewer_listing");
  fs::create_directories(root / "b_empty");
  fs::create_directories(root / ".hidden");
  const fs::path seq = surfrec::test::make_sequence("viewer_listing_seq", 2);
  fs::create_directories(root / "a_sim");
  for (const auto& e : fs::directory_iterator(seq)) fs::copy_file(e.path(), root / "a_sim" / e.path().filename());

  const auto listing = surfrec::viewer::list_directory(root);
  CHECK(listing.error.empty());
  REQUIRE(listing.subfolders.size() == 2);
  CHECK(listing.subfolders[0].name == "a_sim");
  CHECK(listing.subfolders[1].name == "b_empty");
  CHECK(listing.frames == 0);
  CHECK(surfrec::viewer::count_frames(listing.subfolders[0].path) == 2);
  CHECK(surfrec::viewer::count_frames(listing.subfolders[1].path) == 0);

  const auto inside = surfrec::viewer::list_directory(root / "a_sim");
  CHECK(inside.frames == 2);
  CHECK(inside.pattern == "ParticleData_Fluid_{}.bgeo");

  const auto missing = surfrec::viewer::list_directory(root / "nope");
  CHECK_FALSE(missing.error.empty());
}
