#include "core/file_info.h"

#include <hdf5.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/flo.h"
#include "core/hdf5_io.h"
#include "core/npy.h"
#include "core/npz.h"
#include "core/pfm.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {
namespace fs = std::filesystem;

// 4 frames of 8 x 6 with depth 2 m everywhere; 2 tracks, 2 of the 8 (track, frame) entries
// occluded, one track without a query.
Sequence SmallSequence() {
  Sequence seq;
  seq.name = "small";
  seq.source_format = "synth";
  seq.width = 8;
  seq.height = 6;
  std::vector<FrameData> frames(4);
  for (int t = 0; t < 4; ++t) {
    frames[t].rgb = cv::Mat(6, 8, CV_8UC3, cv::Scalar(t, 2 * t, 3 * t));
    frames[t].depth = cv::Mat(6, 8, CV_32FC1, cv::Scalar(2.0f));
    Camera cam;
    cam.intrinsics = Intrinsics::FromMatrix(Eigen::Matrix3d::Identity(), 8, 6);
    cam.intrinsics.fx = cam.intrinsics.fy = 10;
    cam.intrinsics.cx = 3.5;
    cam.intrinsics.cy = 2.5;
    seq.cameras.push_back(cam);
  }
  seq.frames = std::make_shared<InMemoryFrames>(std::move(frames));
  TrackSet tracks(2, 4);
  for (size_t i = 0; i < tracks.xyz.size(); ++i) tracks.xyz[i] = static_cast<float>(i % 3);
  tracks.occluded[1] = tracks.occluded[6] = 1;
  tracks.query_frame = {0, -1};
  seq.gt = tracks;
  return seq;
}

TEST_CASE("file_info_describes_lt3d_sequence_files", "[file_info]") {
  const fs::path path = test::ScratchDir("info_sequence") / "seq.h5";
  WriteSequenceHdf5(path, SmallSequence());
  const FileInfo info = DescribeFile(path);
  CHECK(info.name == path.string());
  CHECK(info.format == "lt3d HDF5 sequence");
  CHECK(info.Field("schema version") == "1");
  CHECK(info.Field("name") == "small");
  CHECK(info.Field("source format") == "synth");
  CHECK(info.Field("frames") == "4");
  CHECK(info.Field("image size") == "8 x 6 (W x H)");
  CHECK(info.Field("images") == "rgb, depth");
  CHECK(info.Field("depth (frame 0, m)") == "[2, 2], 100.0% of pixels with depth");
  CHECK(info.Field("tracks") == "2");
  CHECK(info.Field("query mode") == "first");
  CHECK(info.Field("tracks with a query") == "50.0% (1 of 2)");
  CHECK(info.Field("occluded share (of valid)") == "25.0% (2 of 8)");
  CHECK(info.Field("xyz extent (valid, m)") == "x [0, 0], y [1, 1], z [2, 2]");
  CHECK(info.Field("problem").empty());

  const FileInfo* rgb = info.Entry("/frames/rgb");
  REQUIRE(rgb != nullptr);
  CHECK(rgb->Field("shape") == "(4, 6, 8, 3)");
  CHECK(rgb->Field("dtype") == "uint8");
  CHECK(rgb->Field("chunks") == "(1, 6, 8, 3)");
  CHECK(rgb->Field("filters") == "shuffle + gzip 4");
  REQUIRE(info.Entry("/tracks/query_frame") != nullptr);
  CHECK(info.Entry("/tracks/query_frame")->Field("shape") == "(2,)");
  CHECK(info.Entry("/tracks/query_frame")->Field("dtype") == "int32");

  const std::string text = info.ToString();
  CHECK_THAT(text, Catch::StartsWith(path.string() + ": lt3d HDF5 sequence\n"));
  CHECK_THAT(text, Catch::Contains("\n  frames: 4\n"));
  CHECK_THAT(
      text,
      Catch::Contains("    /frames/rgb: shape (4, 6, 8, 3), dtype uint8, chunks (1, 6, 8, 3)"));

  const nlohmann::ordered_json json = info.ToJson();
  CHECK(json["format"] == "lt3d HDF5 sequence");
  CHECK(json["fields"]["frames"] == "4");
  CHECK(json["fields"].begin().key() == "file size");
  bool found = false;
  for (const auto& entry : json["entries"]) found = found || entry["name"] == "/camera/K";
  CHECK(found);
}

TEST_CASE("file_info_describes_predictions_and_reports_damaged_lt3d_files", "[file_info]") {
  const fs::path dir = test::ScratchDir("info_prediction");
  Prediction pred;
  pred.tracks = TrackSet(3, 2);
  pred.tracks.occluded[0] = 1;
  pred.method = "const_velocity";
  pred.occlusion_score = {0.f, 0.25f, 0.5f, 0.75f, 1.f, 0.5f};
  WritePredictionHdf5(dir / "pred.h5", pred, "seq7");
  FileInfo info = DescribeFile(dir / "pred.h5");
  CHECK(info.format == "lt3d HDF5 prediction");
  CHECK(info.Field("method") == "const_velocity");
  CHECK(info.Field("video") == "seq7");
  CHECK(info.Field("tracks") == "3");
  CHECK(info.Field("predicted occluded share (of valid)") == "16.7% (1 of 6)");
  CHECK(info.Field("occlusion score range") == "[0, 1]");

  {
    std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t file = H5Fopen((dir / "pred.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(file >= 0);
    REQUIRE(H5Ldelete(file, "/tracks/valid", H5P_DEFAULT) >= 0);
    H5Fclose(file);
  }
  info = DescribeFile(dir / "pred.h5");
  CHECK(info.format == "lt3d HDF5 prediction");
  CHECK_THAT(info.Field("problem"), Catch::Contains("/tracks/valid") && Catch::Contains("missing"));
  CHECK(info.Entry("/tracks/xyz") != nullptr);

  const std::string bytes = ReadFileBytes(dir / "pred.h5");
  WriteFileAtomic(dir / "cut.h5", bytes.substr(0, bytes.size() / 2));
  CHECK_THROWS_AS(DescribeFile(dir / "cut.h5"), FormatError);
}

TEST_CASE("file_info_describes_scene_flow_files", "[file_info]") {
  const fs::path path = test::ScratchDir("info_sceneflow") / "pairs.h5";
  std::vector<SceneFlowPair> pairs(2);
  for (int i = 0; i < 2; ++i) {
    pairs[i].pc1 = Eigen::MatrixXf::Zero(10 + i, 3);
    pairs[i].flow = Eigen::MatrixXf::Zero(10 + i, 3);
    pairs[i].flow.col(2).setConstant(0.5f);
    pairs[i].pc2 = Eigen::MatrixXf::Ones(4, 3);
  }
  WriteSceneFlowPairsHdf5(path, pairs);
  const FileInfo info = DescribeFile(path);
  CHECK(info.format == "lt3d HDF5 sceneflow");
  CHECK(info.Field("pairs") == "2");
  CHECK(info.Field("pc1 points per pair") == "[10, 11]");
  CHECK(info.Field("flow magnitude (m)") == "[0.5, 0.5]");
}

TEST_CASE("file_info_lists_the_datasets_of_any_hdf5_file", "[file_info]") {
  const fs::path path = test::ScratchDir("info_hdf5") / "other.hdf5";
  {
    std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(file >= 0);
    const hid_t group = H5Gcreate2(file, "a", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t dims[2] = {5, 2};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t ds =
        H5Dcreate2(group, "b", H5T_STD_I16LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t scalar = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate2(file, "answer", H5T_STD_I32LE, scalar, H5P_DEFAULT, H5P_DEFAULT);
    const int answer = 42;
    H5Awrite(attr, H5T_NATIVE_INT, &answer);
    H5Aclose(attr);
    H5Sclose(scalar);
    H5Dclose(ds);
    H5Sclose(space);
    H5Gclose(group);
    REQUIRE(H5Fclose(file) >= 0);
  }
  const FileInfo info = DescribeFile(path);
  CHECK(info.format == "HDF5");
  CHECK(info.Field("attribute answer") == "42");
  CHECK(info.Field("groups") == "1");
  CHECK(info.Field("datasets") == "1");
  REQUIRE(info.Entry("/a/b") != nullptr);
  CHECK(info.Entry("/a/b")->Field("shape") == "(5, 2)");
  CHECK(info.Entry("/a/b")->Field("dtype") == "int16");
  CHECK(info.Entry("/a/b")->Field("chunks").empty());
}

// lt3d info lists the attributes of foreign HDF5 files; a string attribute whose global heap
// collection libhdf5 1.10 would loop on is shown as unreadable instead (hdf5_read_driver.h).
TEST_CASE("file_info_survives_a_damaged_string_attribute_of_a_foreign_hdf5_file", "[file_info]") {
  const fs::path path = test::ScratchDir("info_heap") / "other.h5";
  {
    std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(file >= 0);
    const hid_t scalar = H5Screate(H5S_SCALAR), text = H5Tcopy(H5T_C_S1);
    H5Tset_size(text, H5T_VARIABLE);
    const hid_t attr = H5Acreate2(file, "note", text, scalar, H5P_DEFAULT, H5P_DEFAULT);
    const char* note = "hello";
    REQUIRE(H5Awrite(attr, text, &note) >= 0);
    H5Aclose(attr);
    H5Tclose(text);
    H5Sclose(scalar);
    REQUIRE(H5Fclose(file) >= 0);
  }
  REQUIRE(DescribeFile(path).Field("attribute note") == "hello");

  // Zero the header of the collection's free-space object, right after the one string.
  std::string bytes = ReadFileBytes(path);
  const size_t collection = bytes.find(std::string("GCOL\x01", 5));
  REQUIRE(collection != std::string::npos);
  const size_t free_space = collection + 16 + 16 + 8;  // header, "hello"'s header, 8 padded bytes
  REQUIRE(bytes.substr(collection + 32, 5) == "hello");
  std::fill_n(&bytes[free_space], 16, '\0');
  WriteFileAtomic(path, bytes);
  const FileInfo info = DescribeFile(path);
  CHECK(info.format == "HDF5");
  CHECK(info.Field("attribute note") == "(not shown)");
}

TEST_CASE("file_info_describes_npy_and_npz_arrays", "[file_info]") {
  const fs::path dir = test::ScratchDir("info_numpy");
  const float values[6] = {1.f, -1.f, 5.f, std::numeric_limits<float>::quiet_NaN(), 0.f, 2.f};
  WriteNpy(dir / "a.npy", NpyArray::FromFloat({2, 3}, values));
  FileInfo info = DescribeFile(dir / "a.npy");
  CHECK(info.format == "npy");
  CHECK(info.Field("dtype") == "<f4");
  CHECK(info.Field("shape") == "(2, 3)");
  CHECK(info.Field("value range") == "[-1, 5]");
  CHECK(info.Field("value range non-finite values") == "1");

  // Recognised by content, not by name.
  fs::copy_file(dir / "a.npy", dir / "a.bin");
  CHECK(DescribeFile(dir / "a.bin").format == "npy");

  const uint8_t mask[4] = {0, 1, 1, 0};
  const int32_t ids[3] = {7, 8, 9};
  WriteNpz(dir / "b.npz",
           {{"mask", NpyArray::FromUInt8({2, 2}, mask)}, {"ids", NpyArray::FromInt32({3}, ids)}},
           true);
  info = DescribeFile(dir / "b.npz");
  CHECK(info.format == "npz");
  CHECK(info.Field("arrays") == "2");
  REQUIRE(info.entries.size() == 2);
  CHECK(info.entries[0].name == "mask");
  CHECK(info.entries[0].Field("dtype") == "|u1");
  CHECK(info.entries[0].Field("shape") == "(2, 2)");
  CHECK(info.entries[0].Field("value range") == "[0, 1]");
  CHECK(info.Entry("ids")->Field("shape") == "(3,)");
  CHECK(info.Entry("ids")->Field("value range") == "[7, 9]");
  CHECK_THAT(info.ToString(),
             Catch::Contains("    ids: dtype <i4, shape (3,), value range [7, 9]\n"));
}

TEST_CASE("file_info_describes_pfm_and_flo_files", "[file_info]") {
  const fs::path dir = test::ScratchDir("info_flow");
  cv::Mat disparity(3, 4, CV_32FC1, cv::Scalar(1.5f));
  disparity.at<float>(2, 3) = -0.5f;
  WritePfm(dir / "d.pfm", disparity);
  FileInfo info = DescribeFile(dir / "d.pfm");
  CHECK(info.format == "PFM");
  CHECK(info.Field("size") == "4 x 3 (W x H)");
  CHECK(info.Field("channels") == "1");
  CHECK(info.Field("value range") == "[-0.5, 1.5]");

  cv::Mat flow(2, 5, CV_32FC2, cv::Scalar(3.f, -4.f));
  flow.at<cv::Vec2f>(1, 1) = cv::Vec2f(1e10f, 0.f);
  WriteFlo(dir / "f.flo", flow);
  info = DescribeFile(dir / "f.flo");
  CHECK(info.format == "FLO");
  CHECK(info.Field("size") == "5 x 2 (W x H)");
  CHECK(info.Field("u range (px)") == "[3, 3]");
  CHECK(info.Field("v range (px)") == "[-4, -4]");
  CHECK(info.Field("magnitude range (px)") == "[5, 5]");
  CHECK(info.Field("unknown flow pixels") == "1");
}

TEST_CASE("file_info_describes_images_and_exr_files", "[file_info]") {
  const fs::path dir = test::ScratchDir("info_images");
  // OpenCV writes BGR: blue 10, green 20, red 200 everywhere.
  REQUIRE(cv::imwrite((dir / "c.png").string(), cv::Mat(4, 6, CV_8UC3, cv::Scalar(10, 20, 200))));
  FileInfo info = DescribeFile(dir / "c.png");
  CHECK(info.format == "PNG image");
  CHECK(info.Field("size") == "6 x 4 (W x H)");
  CHECK(info.Field("channels") == "3");
  CHECK(info.Field("depth") == "8-bit unsigned");
  CHECK(info.Field("R range") == "[200, 200]");
  CHECK(info.Field("B range") == "[10, 10]");

  cv::Mat depth16(3, 3, CV_16UC1, cv::Scalar(1000));
  depth16.at<uint16_t>(0, 0) = 65535;
  REQUIRE(cv::imwrite((dir / "d.png").string(), depth16));
  info = DescribeFile(dir / "d.png");
  CHECK(info.Field("depth") == "16-bit unsigned");
  CHECK(info.Field("value range") == "[1000, 65535]");

  REQUIRE(cv::imwrite((dir / "g.jpg").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(128))));
  CHECK(DescribeFile(dir / "g.jpg").format == "JPEG image");

  {
    const int width = 3, height = 2;
    std::vector<float> z = {1.f, 2.f, 3.f, 4.f, 5.f, std::numeric_limits<float>::infinity()};
    Imf::Header header(width, height);
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    Imf::OutputFile out((dir / "z.exr").c_str(), header);
    Imf::FrameBuffer frame_buffer;
    frame_buffer.insert(
        "Z",
        Imf::Slice(
            Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float), sizeof(float) * width));
    out.setFrameBuffer(frame_buffer);
    out.writePixels(height);
  }
  info = DescribeFile(dir / "z.exr");
  CHECK(info.format == "OpenEXR");
  CHECK(info.Field("size") == "3 x 2 (W x H)");
  CHECK(info.Field("channels") == "1");
  REQUIRE(info.Entry("Z") != nullptr);
  CHECK(info.Entry("Z")->Field("type") == "float32");
  CHECK(info.Entry("Z")->Field("range") == "[1, 5]");
  CHECK(info.Entry("Z")->Field("non-finite values") == "1");
}

TEST_CASE("file_info_rejects_unknown_formats_and_missing_files", "[file_info]") {
  const fs::path dir = test::ScratchDir("info_unknown");
  WriteFileAtomic(dir / "notes.txt", "hello\n");
  try {
    DescribeFile(dir / "notes.txt");
    FAIL("no error");
  } catch (const FormatError& e) {
    CHECK_THAT(e.what(),
               Catch::Contains("notes.txt: unrecognised file format") && Catch::Contains(".npz"));
  }
  CHECK_THROWS_AS(DescribeFile(dir / "absent.h5"), IoError);
  CHECK_THROWS_AS(DescribeFile(dir), IoError);
  WriteFileAtomic(dir / "bad.npy", std::string("\x93NUMPY\x01\x00", 8) + "garbage");
  CHECK_THROWS_AS(DescribeFile(dir / "bad.npy"), FormatError);
}

}  // namespace
}  // namespace lt3d
