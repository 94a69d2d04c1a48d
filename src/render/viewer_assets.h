// The replay viewer's page, style and script (src/render/viewer/*), embedded
// at build time: viewer.html holds {{title}}, {{style}}, {{episode}} and
// {{script}}, which viewer_html() fills.
#pragma once

namespace sarad::render {

extern const char* const kViewerPage;
extern const char* const kViewerStyle;
extern const char* const kViewerScript;

}  // namespace sarad::render
