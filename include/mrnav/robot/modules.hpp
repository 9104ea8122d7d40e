// The ablation switches of the paper's study (DESIGN §1): which of LH, MH and SH are on. They are
// run-time options: SH off -> safe = desired acceleration; MH off -> reference = desired
// trajectory; LH off -> LH plans on an empty prior map (straight lines), it still draws goals.
#pragma once

#include <cctype>
#include <stdexcept>
#include <string>
#include <string_view>

namespace mrnav::robot {

struct Modules {
  bool lh = true;  ///< LH plans on the prior map (off: on an empty map)
  bool mh = true;  ///< MH (DREAM) computes the reference trajectory (off: reference = desired)
  bool sh = true;  ///< SH (SBC filter) makes the desired acceleration safe (off: safe = desired)

  /// "lh,mh,sh", any subset in any order separated by ',' or '+', or "none".
  /// @throws std::invalid_argument naming the bad word and the valid ones.
  static Modules parse(std::string_view text) {
    Modules m{false, false, false};
    if (text == "none") return m;
    if (text.empty()) throw std::invalid_argument("modules: empty; expected e.g. 'lh,mh,sh' or 'none'");
    std::size_t start = 0;
    while (start <= text.size()) {
      std::size_t end = text.find_first_of(",+", start);
      if (end == std::string_view::npos) end = text.size();
      std::string word(text.substr(start, end - start));
      for (auto& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (word == "lh") m.lh = true;
      else if (word == "mh") m.mh = true;
      else if (word == "sh") m.sh = true;
      else
        throw std::invalid_argument("modules: unknown module '" + word +
                                    "' in '" + std::string(text) + "'; expected lh, mh, sh (e.g. 'lh,mh,sh') or 'none'");
      start = end + 1;
    }
    return m;
  }
  /// Canonical text: "lh,mh,sh", "lh,sh", ..., or "none".
  std::string to_string() const {
    std::string s;
    if (lh) s += "lh";
    if (mh) s += s.empty() ? "mh" : ",mh";
    if (sh) s += s.empty() ? "sh" : ",sh";
    return s.empty() ? "none" : s;
  }
  /// The paper's table label: "LH+MH+SH", "SH", ...
  std::string label() const {
    std::string s;
    if (lh) s += "LH";
    if (mh) s += s.empty() ? "MH" : "+MH";
    if (sh) s += s.empty() ? "SH" : "+SH";
    return s.empty() ? "none" : s;
  }
  bool operator==(const Modules& o) const { return lh == o.lh && mh == o.mh && sh == o.sh; }
};

}  // namespace mrnav::robot
