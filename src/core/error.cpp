#include <furrow/core/error.h>

// The error types are header-only; this unit anchors the target and keeps the layout uniform.
namespace furrow {}
