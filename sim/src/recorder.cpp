// Event log writer and hash (see recorder.hpp for the format).
#include "mrnav/sim/recorder.hpp"

#include <algorithm>
#include <cinttypes>
#include <stdexcept>

namespace mrnav::sim {

std::string LogHash::hex() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, h_);
  return buf;
}

Recorder::Recorder(const std::string& path) {
  line_.reserve(512);
  if (!path.empty()) {
    file_ = std::fopen(path.c_str(), "wb");
    if (!file_) throw std::runtime_error("cannot open event log '" + path + "' for writing");
  }
}

Recorder::~Recorder() {
  if (file_) std::fclose(file_);
}

Recorder& Recorder::begin(char tag) {
  line_.clear();
  line_.push_back(tag);
  return *this;
}

Recorder& Recorder::add(double v) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, " %.17g", v);
  line_.append(buf, static_cast<std::size_t>(n));
  return *this;
}

Recorder& Recorder::add(std::int64_t v) {
  char buf[24];
  const int n = std::snprintf(buf, sizeof buf, " %" PRId64, v);
  line_.append(buf, static_cast<std::size_t>(n));
  return *this;
}

Recorder& Recorder::add(std::string_view word) {
  line_.push_back(' ');
  line_.append(word);
  return *this;
}

void Recorder::end() {
  line_.push_back('\n');
  put(line_);
}

void Recorder::comment(std::string_view text) {
  line_.assign("# ");
  line_.append(text);
  line_.push_back('\n');
  put(line_);
}

void Recorder::put(std::string_view s) {
  if (held_) {
    held_->append(s);
    return;
  }
  hash_.update(s);
  ++lines_;
  bytes_ += s.size();
  if (file_) std::fwrite(s.data(), 1, s.size(), file_);
}

void Recorder::splice(std::string_view held) {
  hash_.update(held);
  lines_ += static_cast<std::uint64_t>(std::count(held.begin(), held.end(), '\n'));
  bytes_ += held.size();
  if (file_) std::fwrite(held.data(), 1, held.size(), file_);
}

void Recorder::flush() {
  if (file_) std::fflush(file_);
}

}  // namespace mrnav::sim
