// A scene's sections as the modules' Params (the inverse of the schema's defaults, which are
// taken from Params{}; tests/test_scene.cpp checks that an empty section gives Params{} back).
#pragma once
#include "src/growth/growth.h"
#include "src/mechanics/mechanics.h"
#include "src/scene/scene.h"
#include "src/turing/params.h"

namespace tv::scene {

mech::Params mechanics_params(const Scene& sc);  // [mechanics], validated
chem::Params turing_params(const Scene& sc);     // [turing], validated
growth::Params growth_params(const Scene& sc);   // [growth] (+ [division] v_th), validated

}  // namespace tv::scene
