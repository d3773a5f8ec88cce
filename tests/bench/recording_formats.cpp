// recording.mcap against the older recording.pb for the same steps: reads a recording (either
// format), writes its steps again with recording::Writer (MCAP, every channel) and with
// recording::LegacyWriter (recording.pb, format 2), flushing every 50 steps as the recorder does
// at 1 kHz, and prints each file's bytes per step and the writer's CPU time per step (the
// recorder thread's work per record, this thread's CPU clock). Also times read() of each.
//   recording_formats RECORDING [OUT_DIR]
#include <time.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "teleop/recording/recording.hpp"

namespace {

double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

template <class W>
void write_as(const char* label, const std::string& path, const teleop::recording::Contents& c) {
  const double t0 = cpu_s();
  {
    W w(path, c.header);
    std::size_t k = 0;
    for (const teleop::recording::StepRecord& s : c.steps) {
      w.write(s);
      if (++k % 50 == 0) w.flush();
    }
  }
  const double write_s = cpu_s() - t0;
  const double t1 = cpu_s();
  const teleop::recording::Contents back = teleop::recording::read(path);
  const double read_s = cpu_s() - t1;
  const auto bytes = std::filesystem::file_size(path);
  const double n = static_cast<double>(c.steps.size());
  std::printf(
      "%-15s %10ju bytes, %7.1f B/step; write %6.2f us/step CPU (%.2f %% of a core at "
      "1 kHz), read %5.2f us/step; %zu steps back, %s\n",
      label, static_cast<std::uintmax_t>(bytes), static_cast<double>(bytes) / n, write_s / n * 1e6,
      write_s / n * 1e3 * 100, read_s / n * 1e6, back.steps.size(),
      back.complete ? "complete" : "INCOMPLETE");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: recording_formats RECORDING [OUT_DIR]\n");
    return 2;
  }
  const std::string out = argc > 2 ? argv[2] : std::filesystem::temp_directory_path().string();
  std::filesystem::create_directories(out);
  const teleop::recording::Contents c = teleop::recording::read(argv[1]);
  std::printf("%s: %zu steps, producer %s, sides %s%s, dof %d\n", argv[1], c.steps.size(),
              c.header.producer.c_str(), c.header.has_master ? "m" : "",
              c.header.has_slave ? "s" : "", c.header.dof);
  write_as<teleop::recording::Writer>("recording.mcap", out + "/formats.mcap", c);
  write_as<teleop::recording::LegacyWriter>("recording.pb", out + "/formats.pb", c);
  return 0;
}
