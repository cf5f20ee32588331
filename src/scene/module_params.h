// A scene's sections as Params: every key of the section's table (src/param_table.h) that the
// scene holds, given or defaulted, over Params{} (whose member initialisers are the schema's
// defaults; tests/test_scene.cpp checks that an empty section gives Params{} back). A section the
// scene lacks gives Params{}.
#pragma once
#include "src/growth/growth.h"
#include "src/mechanics/mechanics.h"
#include "src/scene/scene.h"
#include "src/scene/sections.h"
#include "src/turing/params.h"

namespace tv::scene {

// Every key of `t` the scene's `section` holds (given or defaulted) into p.
template <class P>
void read_table(const Scene& sc, const char* section, const param::Table<P>& t, P& p) {
  for (const auto& k : t)
    if (sc.has_key(section, k.name)) k.set(p, sc.value(section, k.name));
}
template <class P>
P read_section(const Scene& sc, const char* section, const param::Table<P>& t) {
  P p;
  read_table(sc, section, t, p);
  return p;
}

mech::Params mechanics_params(const Scene& sc);  // [mechanics] (+ run.threads, [reconnection] crossing), validated
chem::Params turing_params(const Scene& sc);     // [turing], validated
growth::Params growth_params(const Scene& sc);   // [growth] (+ [division] v_th), validated

inline RunParams run_params(const Scene& sc) { return read_section(sc, "run", run_table()); }
inline TissueParams tissue_params(const Scene& sc) { return read_section(sc, "tissue", tissue_table()); }
inline topo::DivisionParams division_params(const Scene& sc) {
  return read_section(sc, "division", division_table());
}
inline ReconnectionParams reconnection_params(const Scene& sc) {
  return read_section(sc, "reconnection", reconnection_table());
}
inline OutputParams output_params(const Scene& sc) { return read_section(sc, "output", output_table()); }
inline FramesParams frames_params(const Scene& sc) { return read_section(sc, "output.frames", frames_table()); }

// The species a run folder's resolved scene (dir/scene.toml) names in output.species (what its
// series.csv counts spots of), or "" when the folder has no scene.toml. Throws like Scene::load.
std::string run_folder_species(const std::string& dir);

}  // namespace tv::scene
