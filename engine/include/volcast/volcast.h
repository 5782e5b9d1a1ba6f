// Everything a host application uses, in one include (docs/api.md walks through it).
#pragma once

#include "volcast/camera.h"
#include "volcast/check.h"
#include "volcast/compatibility.h"
#include "volcast/devices.h"
#include "volcast/error.h"
#include "volcast/frames.h"
#include "volcast/generators.h"
#include "volcast/image.h"
#include "volcast/lighting.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/settings.h"
#include "volcast/transfer_function.h"
#include "volcast/version.h"
#include "volcast/volume.h"
#include "volcast/volume_file.h"
