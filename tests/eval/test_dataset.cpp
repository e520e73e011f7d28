// Ground-truth parsing and the two dataset layouts, on small folders made under the build
// tree's testdata (frame files are empty: the readers only list them).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"
#include "tracker/eval/dataset.h"

using namespace exot;
namespace fs = std::filesystem;

namespace {

using namespace exot_test;

const ScratchDir scratch("dataset");

void make_frames(const std::string& dir, int n, const char* ext = ".png") {
    fs::create_directories(dir);
    for (int i = 0; i < n; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "/%04d%s", i + 1, ext);
        write_text(dir + name, "");
    }
}

}  // namespace

TEST_CASE("box_present: finite with positive size") {
    CHECK(box_present(Box{1, 2, 3, 4}));
    CHECK(box_present(Box{-5, -5, 3, 4}));  // partly outside the frame still counts as present
    CHECK_FALSE(box_present(Box{-1, -1, -1, -1}));
    CHECK_FALSE(box_present(Box{10, 10, 0, 4}));
    CHECK_FALSE(box_present(Box{10, 10, 4, -2}));
    CHECK_FALSE(box_present(Box{NAN, 10, 4, 4}));
    CHECK_FALSE(box_present(Box{10, 10, INFINITY, 4}));
}

TEST_CASE("ground truth: commas, tabs and spaces; absent boxes; trailing blank lines") {
    const std::string d = scratch.fresh("gt");
    write_text(d + "/gt.txt",
               "1,2,3,4\n5\t6\t7\t8\r\n  9   10 11\t12  \n-1,-1,-1,-1\nnan,nan,nan,nan\n0,0,0,5\n1.5, 2.5, 3.5, 4.5\n\n\n");
    const std::vector<Box> b = read_ground_truth(d + "/gt.txt");
    REQUIRE(b.size() == 7);
    CHECK((b[0].x == 1 && b[0].y == 2 && b[0].w == 3 && b[0].h == 4));
    CHECK((b[1].x == 5 && b[1].h == 8));
    CHECK((b[2].x == 9 && b[2].y == 10 && b[2].w == 11 && b[2].h == 12));
    CHECK((b[6].x == 1.5 && b[6].h == 4.5));
    const bool expected[7] = {true, true, true, false, false, false, true};
    for (int i = 0; i < 7; ++i) CHECK(box_present(b[i]) == expected[i]);
}

TEST_CASE("ground truth: unparsable lines name the file and line") {
    const std::string d = scratch.fresh("gt_bad");
    const char* bad[] = {"1,2,3\n", "1,2,3,4,5\n", "a,b,c,d\n", "1,2,3,4x\n", "1,2,3,4\n\n5,6,7,8\n"};
    const char* line[] = {":1:", ":1:", ":1:", ":1:", ":2:"};
    for (int i = 0; i < 5; ++i) {
        write_text(d + "/gt.txt", bad[i]);
        const std::string e = error_of([&] { read_ground_truth(d + "/gt.txt"); });
        CAPTURE(bad[i]);
        CHECK(contains(e, d + "/gt.txt" + line[i]));
        CHECK(contains(e, "expected 4 numbers"));
    }
    CHECK(contains(error_of([&] { read_ground_truth(d + "/missing.txt"); }), "cannot open"));
}

TEST_CASE("single folder: frames beside groundtruth.txt") {
    const std::string d = scratch.fresh("clip");
    make_frames(d, 3);
    write_text(d + "/init.txt", "1,1,5,5\n");  // other files are ignored
    write_text(d + "/groundtruth.txt", "-1,-1,-1,-1\n1,1,5,5\n2,2,5,5\n");
    REQUIRE(is_sequence_folder(d));
    const Sequence s = read_sequence(d);
    CHECK(s.name == "clip");
    REQUIRE(s.size() == 3);
    CHECK(s.frames[0] == d + "/0001.png");
    CHECK(s.frames[2] == d + "/0003.png");
    CHECK_FALSE(s.present(0));
    CHECK(s.present(1));
    CHECK(s.first_present() == 1);
    CHECK(read_sequence(d + "/", "named").name == "named");
    CHECK(read_sequence(d + "/").name == "clip");

    // Line count differing from the frame count.
    write_text(d + "/groundtruth.txt", "1,1,5,5\n2,2,5,5\n");
    const std::string e = error_of([&] { read_sequence(d); });
    CHECK(contains(e, "2 boxes for 3 frames"));
    write_text(d + "/groundtruth.txt", "1,1,5,5\n2,2,5,5\n3,3,5,5\n4,4,5,5\n");
    CHECK(contains(error_of([&] { read_sequence(d); }), "4 boxes for 3 frames"));
    // Missing folder, no ground truth, no frames.
    CHECK(contains(error_of([&] { read_sequence(d + "/nope"); }), "folder not found"));
    const std::string empty = scratch.fresh("no_gt");
    make_frames(empty, 2);
    CHECK(contains(error_of([&] { read_sequence(empty); }), "no groundtruth_rect.txt or groundtruth.txt"));
    const std::string noframes = scratch.fresh("no_frames");
    write_text(noframes + "/groundtruth.txt", "1,1,5,5\n");
    CHECK(contains(error_of([&] { read_sequence(noframes); }), "no PNG or JPEG frames"));
}

TEST_CASE("TREK-150 layout: img/ and groundtruth_rect.txt, one level of grouping") {
    const std::string root = scratch.fresh("trek");
    make_frames(root + "/seqA/img", 2, ".jpg");
    write_text(root + "/seqA/groundtruth_rect.txt", "10\t10\t20\t20\n-1\t-1\t-1\t-1\n");
    write_text(root + "/seqA/frames.txt", "1\n");
    make_frames(root + "/P01/P01-P01_01-7/img", 3, ".jpg");
    write_text(root + "/P01/P01-P01_01-7/groundtruth_rect.txt", "1 1 4 4\n2 2 4 4\n3 3 4 4\n");
    fs::create_directories(root + "/notes/empty");  // neither a sequence nor holding one: ignored
    write_text(root + "/readme.txt", "not a folder\n");

    const std::vector<Sequence> seqs = read_trek150(root);
    REQUIRE(seqs.size() == 2);
    CHECK(seqs[0].name == "P01/P01-P01_01-7");  // name order: "P01" < "notes" < "seqA"
    CHECK(seqs[0].size() == 3);
    CHECK(seqs[0].frames[0] == root + "/P01/P01-P01_01-7/img/0001.jpg");
    CHECK(seqs[1].name == "seqA");
    CHECK(seqs[1].present(0));
    CHECK_FALSE(seqs[1].present(1));
    CHECK(read_dataset(root).size() == 2);
    const std::vector<Sequence> one = read_dataset(root + "/seqA");
    REQUIRE(one.size() == 1);
    CHECK(one[0].name == "seqA");

    // img/ wins over frames lying beside the ground truth.
    make_frames(root + "/seqA", 5);
    CHECK(read_sequence(root + "/seqA").size() == 2);

    // A broken sequence inside the root is reported with its path.
    write_text(root + "/seqA/groundtruth_rect.txt", "10,10,20,20\n");
    CHECK(contains(error_of([&] { read_trek150(root); }), "seqA/groundtruth_rect.txt: 1 boxes for 2 frames"));

    CHECK(contains(error_of([&] { read_trek150(root + "/notes"); }), "no sequence folders"));
    CHECK(contains(error_of([&] { read_dataset(root + "/missing"); }), "folder not found"));
    CHECK(contains(error_of([&] { read_dataset(root + "/readme.txt"); }), "not a folder"));
}
