// The strict JSON parse every reader of the suite goes through (parse_json and read_json of
// results_io.hpp): the error it throws, with where in the document, and the parse with a depth
// limit of the caller's own.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "ctol/foundation/errors.hpp"

namespace ctol {

// A text refused as JSON: "<what> is not valid JSON: <reason> (at /command/parameters)". The
// place is data, as a JSON pointer ("" for the whole document) and as the dotted path the
// readers of parameters name ("command.parameters", "initial_state[2]", "" for the whole).
class JsonError : public InputError {
 public:
  JsonError(std::string_view what, std::string reason, std::string pointer, std::string dotted)
      : InputError(std::string(what) + " is not valid JSON: " + reason + " (at " +
                   (pointer.empty() ? std::string("the top level") : pointer) + ")"),
        reason_(std::move(reason)),
        pointer_(std::move(pointer)),
        dotted_(std::move(dotted)) {}
  const std::string& reason() const { return reason_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& dotted_path() const { return dotted_; }

 private:
  std::string reason_, pointer_, dotted_;
};

// Parses `text` as one JSON document, refusing with JsonError (naming `what` and the place): a
// NUL byte anywhere (the parser would take it for the end of the text) or in a string or key
// (\u0000), a key given twice in one object (the place is the object's), a number beyond the
// range of a double, nesting deeper than `max_depth`, and text that is not JSON.
nlohmann::json parse_json(std::string_view text, std::string_view what, int max_depth);

}  // namespace ctol
