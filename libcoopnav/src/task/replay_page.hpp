// The replay page's HTML template (src/task/replay_page.html), compiled into the library by
// cmake/EmbedTextFile.cmake.
#pragma once

#include <string>

namespace coopnav::detail {

// The template holds two markers the writer replaces: "@COOPNAV_REPLAY_TITLE@" (a JSON string)
// and "@COOPNAV_REPLAY_DATA@" (the JSON object), each with its double quotes.
const std::string& ReplayPageTemplate();

}  // namespace coopnav::detail
