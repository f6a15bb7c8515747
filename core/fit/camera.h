// The pinhole camera lives in core/geom/camera.h (torch-free, shared with render/).
#pragma once
#include "core/geom/camera.h"
