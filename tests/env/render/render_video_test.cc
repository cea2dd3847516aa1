// Video encoding through ffmpeg: the file holds every frame at the requested size and rate
// (read back with ffprobe), and every encoder failure is an error result, never a crash.
#include "env/render/video.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "base/mujoco/mujoco_handles.h"
#include "env/render/recorder.h"
#include "env/render/renderer.h"

namespace armenv::render {
namespace {

// (file name) => a path in the test temp folder unique to this process (several checkouts may
// run the suite at once)
std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/armenv_" + std::to_string(getpid()) + "_" + name;
}

const std::string kArmPath = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/render_arm5.xml";
constexpr int kFrames = 12;

// (video file) => "frames,width,height,rate" as ffprobe reads them
std::string Probe(const std::string& path) {
  const std::string out = path + ".probe";
  const std::string cmd =
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=nb_read_frames,width,height,r_frame_rate -of "
      "default=noprint_wrappers=1 '" +
      path + "' >'" + out + "' 2>&1";
  if (std::system(cmd.c_str()) != 0) return "ffprobe failed";
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// (w, h, shade) => a frame with a moving gradient, so frames differ
Image Frame(int w, int h, int shade) {
  Image image;
  image.width = w;
  image.height = h;
  image.rgb.resize(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      uint8_t* p = image.rgb.data() + 3 * (static_cast<size_t>(y) * w + x);
      p[0] = static_cast<uint8_t>(x * 4 + shade);
      p[1] = static_cast<uint8_t>(y * 4);
      p[2] = static_cast<uint8_t>(shade * 8);
    }
  }
  return image;
}

TEST(RenderVideo, RenderedRolloutFramesAllReachTheFile) {
  ModelPtr m = LoadModelFile(kArmPath);
  DataPtr d = MakeData(m.get());
  RenderOptions options;
  options.width = 65;  // odd sizes are padded to even for H.264
  options.height = 49;
  options.camera = kCameraReach;
  std::unique_ptr<Renderer> renderer;
  Status s = Renderer::Create(m.get(), options, &renderer);
  ASSERT_TRUE(s.ok()) << s.message();

  const std::string path = TempPath("render_video_test.mp4");
  VideoOptions video;
  video.fps = 25;
  std::unique_ptr<VideoWriter> writer;
  s = VideoWriter::Open(path, options.width, options.height, video, &writer);
  ASSERT_TRUE(s.ok()) << s.message();
  Image image;
  for (int i = 0; i < kFrames; ++i) {
    d->qpos[1] = 0.1 * i;
    mj_forward(m.get(), d.get());
    ASSERT_TRUE(renderer->Render(d.get(), &image).ok());
    s = writer->Write(image);
    ASSERT_TRUE(s.ok()) << s.message();
  }
  s = writer->Close();
  ASSERT_TRUE(s.ok()) << s.message();
  const std::string probe = Probe(path);
  EXPECT_NE(probe.find("nb_read_frames=" + std::to_string(kFrames)), std::string::npos) << probe;
  EXPECT_NE(probe.find("width=66"), std::string::npos) << probe;
  EXPECT_NE(probe.find("height=50"), std::string::npos) << probe;
  EXPECT_NE(probe.find("r_frame_rate=25/1"), std::string::npos) << probe;
}

TEST(RenderVideo, GifAndWebmToo) {
  for (const char* ext : {"gif", "webm"}) {
    const std::string path = TempPath("render_video_test.") + ext;
    std::unique_ptr<VideoWriter> writer;
    VideoOptions video;
    video.fps = 10;
    Status s = VideoWriter::Open(path, 32, 24, video, &writer);
    ASSERT_TRUE(s.ok()) << s.message();
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(writer->Write(Frame(32, 24, i)).ok());
    s = writer->Close();
    ASSERT_TRUE(s.ok()) << ext << ": " << s.message();
    EXPECT_NE(Probe(path).find("nb_read_frames=5"), std::string::npos) << ext;
  }
}

TEST(RenderVideo, EncoderFailuresAreErrorResults) {
  std::unique_ptr<VideoWriter> writer;
  VideoOptions video;

  // no ffmpeg: says what to install
  video.ffmpeg = "/nonexistent/ffmpeg";
  Status s = VideoWriter::Open(TempPath("x.mp4"), 32, 24, video, &writer);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("install the Debian package ffmpeg"), std::string::npos)
      << s.message();
  EXPECT_EQ(writer, nullptr);

  // bad arguments
  video = VideoOptions();
  EXPECT_FALSE(VideoWriter::Open(TempPath("x.avi"), 32, 24, video, &writer).ok());
  EXPECT_FALSE(VideoWriter::Open(TempPath("x.mp4"), 0, 24, video, &writer).ok());
  video.fps = -1;
  EXPECT_FALSE(VideoWriter::Open(TempPath("x.mp4"), 32, 24, video, &writer).ok());

  // an unwritable file: ffmpeg's own message comes back, the process goes on
  video = VideoOptions();
  s = VideoWriter::Open("/nonexistent-dir/x.mp4", 320, 240, video, &writer);
  ASSERT_TRUE(s.ok()) << s.message();
  Status write = Status::Ok();
  for (int i = 0; i < 20 && write.ok(); ++i) write = writer->Write(Frame(320, 240, i));
  Status closed = writer->Close();
  EXPECT_FALSE(write.ok() && closed.ok());
  EXPECT_NE((write.ok() ? closed : write).message().find("/nonexistent-dir/x.mp4"),
            std::string::npos);

  // an encoder that dies at once: writes fail with EPIPE, no SIGPIPE kills us
  video.ffmpeg = "false";
  s = VideoWriter::Open(TempPath("y.mp4"), 320, 240, video, &writer);
  ASSERT_TRUE(s.ok()) << s.message();
  write = Status::Ok();
  for (int i = 0; i < 50 && write.ok(); ++i) write = writer->Write(Frame(320, 240, i));
  EXPECT_FALSE(write.ok());
  EXPECT_NE(write.message().find("stopped"), std::string::npos) << write.message();
  EXPECT_FALSE(writer->Write(Frame(320, 240, 0)).ok());  // stays failed
  EXPECT_FALSE(writer->Close().ok());

  // a frame of the wrong size
  video = VideoOptions();
  s = VideoWriter::Open(TempPath("z.mp4"), 32, 24, video, &writer);
  ASSERT_TRUE(s.ok());
  EXPECT_FALSE(writer->Write(Frame(16, 24, 0)).ok());
  EXPECT_TRUE(writer->Write(Frame(32, 24, 0)).ok());
  EXPECT_TRUE(writer->Close().ok());
}

// a passive episode (the arm falls under gravity) recorded frame by frame
TEST(RenderVideo, RecorderRecordsAnEpisode) {
  ModelPtr m = LoadModelFile(kArmPath);
  DataPtr d = MakeData(m.get());
  RecorderOptions options;
  options.render.width = 48;
  options.render.height = 36;
  options.video.fps = 50;
  const std::string path = TempPath("render_recorder_test.mp4");
  VideoRecorder recorder(m.get(), path, options);
  d->qpos[1] = 0.3;
  for (int step = 0; step < kFrames; ++step) {
    for (int k = 0; k < 20; ++k) mj_step(m.get(), d.get());
    recorder.Frame(d.get());
  }
  Status s = recorder.Finish();
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(recorder.frames(), kFrames);
  EXPECT_NE(Probe(path).find("nb_read_frames=" + std::to_string(kFrames)), std::string::npos);
}

// a recorder that cannot record keeps the episode going and reports the first error at the end
TEST(RenderVideo, RecorderFailureNeverStopsTheEpisode) {
  ModelPtr m = LoadModelFile(kArmPath);
  DataPtr d = MakeData(m.get());
  for (const char* what : {"camera", "encoder", "path"}) {
    RecorderOptions options;
    options.render.width = 32;
    options.render.height = 24;
    std::string path = TempPath("render_recorder_fail.mp4");
    if (std::string(what) == "camera") options.render.camera = "nope";
    if (std::string(what) == "encoder") options.video.ffmpeg = "false";
    if (std::string(what) == "path") path = "/nonexistent-dir/v.mp4";
    VideoRecorder recorder(m.get(), path, options);
    int steps = 0;
    for (int step = 0; step < 30; ++step) {
      mj_step(m.get(), d.get());
      recorder.Frame(d.get());
      ++steps;
    }
    EXPECT_EQ(steps, 30);
    Status s = recorder.Finish();
    EXPECT_FALSE(s.ok()) << what;
    EXPECT_FALSE(s.message().empty()) << what;
    EXPECT_TRUE(recorder.failed()) << what;
  }
}

}  // namespace
}  // namespace armenv::render
