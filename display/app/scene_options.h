// The command-line form of the scene (common/scene/scene.h): the options every rendering command shares,
// declared once and read once, so `render`, `reference` and `render --wall` accept the same options and
// fail on them with the same messages.
#pragma once

#include "common/scene/scene.h"
#include "display/app/args.h"

namespace tessera::cli {

// Declares --data (repeatable), --field, --allow-nonfinite, --tf, --camera, --azimuth, --elevation,
// --zoom, --ortho, --dt, --background; with `quality` also --level, --repeat and --seed.
void addSceneOptions(Args& args, bool quality);

// The options as given (syntax checked: numbers, colours); the scene rules check the rest.
SceneOptions sceneOptions(const Args& args);

}  // namespace tessera::cli
