/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: the plugin entry point.
   Registers the package's styles with LAMMPS and nothing else. It refuses
   to load into a LAMMPS other than the version it was compiled for.

   To add a style: include its header and add one line to STYLES below
   (the creator template picks the right constructor for pair/fix/compute).
   For the in-tree build this file is left out: there the styles register
   themselves through their PairStyle()/FixStyle()/ComputeStyle() lines.
------------------------------------------------------------------------- */

#include "lammpsplugin.h"

#include "error.h"
#include "force.h"
#include "lammps.h"
#include "modify.h"

#include "compute_dm2_atom.h"
#include "compute_dm2_break_local.h"
#include "compute_dm2_energy.h"
#include "compute_dm2_strain_atom.h"
#include "compute_dm2_stress_atom.h"
#include "fix_dm2_heat.h"
#include "fix_dm2_history.h"
#include "pair_dm2.h"

#include <cstring>
#include <string>

#ifndef DM2_LAMMPS_VERSION
#error "DM2_LAMMPS_VERSION (the LAMMPS_VERSION of the headers) must be defined by the build"
#endif

using namespace LAMMPS_NS;

namespace {

// Factories with the signatures LAMMPS expects of each kind of style.
template <class T> void *pair_creator(void *lmp)
{
  return new T((LAMMPS *) lmp);
}

template <class T> void *fixlike_creator(void *lmp, int narg, char **arg)
{
  return new T((LAMMPS *) lmp, narg, arg);
}

struct StyleEntry {
  const char *style;    // "pair", "fix", "compute", ...
  const char *name;     // the name used in an input deck
  const char *info;     // shown by LAMMPS when the plugin loads
  lammpsplugin_factory1 *creator1;    // pair, bond, ...: T(LAMMPS *)
  lammpsplugin_factory2 *creator2;    // fix, compute: T(LAMMPS *, int, char **)
};

// The styles of the DM2 package. Examples of further lines:
//   {"fix", "dm2/heat", "DM2 heat conduction", nullptr, &fixlike_creator<FixDM2Heat>},
//   {"compute", "dm2/stress", "DM2 element stress", nullptr, &fixlike_creator<ComputeDM2Stress>},
const StyleEntry STYLES[] = {
    {"pair", "dm2", "DM2 discrete-element pair style (Yano & Horie 1999)", &pair_creator<PairDM2>,
     nullptr},
    {"compute", "dm2/atom", "DM2 links and dissipated energy per element", nullptr,
     &fixlike_creator<ComputeDM2Atom>},
    {"compute", "dm2/break/local", "DM2 broken links, one row per event", nullptr,
     &fixlike_creator<ComputeDM2BreakLocal>},
    {"compute", "dm2/stress/atom", "DM2 per-element stress of Eq. (1)", nullptr,
     &fixlike_creator<ComputeDM2StressAtom>},
    {"compute", "dm2/strain/atom", "DM2 per-element strain and rotation rate, Eqs. (3)-(4)",
     nullptr, &fixlike_creator<ComputeDM2StrainAtom>},
    {"compute", "dm2/energy", "DM2 energy balance", nullptr, &fixlike_creator<ComputeDM2Energy>},
    {"fix", "dm2/heat", "DM2 element temperature: dissipation and conduction", nullptr,
     &fixlike_creator<FixDM2Heat>},
    {"fix", "DM2_NEIGH_HISTORY", "DM2 per-pair history (internal, created by pair dm2)", nullptr,
     &fixlike_creator<FixDM2History>},
};

// LAMMPS up to 4 Feb 2025 keeps one plugin list per process but the style maps per instance:
// when a second LAMMPS instance of the process (a second lammps() in Python) auto-loads the
// plugin, the registration is ignored ("Ignoring load ... must unload existing plugin first")
// and that instance would not know the styles (later versions restore them into each new
// instance). The plugin stays loaded in the process (the second dlopen holds it), so the
// creators are put into this instance's maps, as LAMMPS's own registration does.
void add_to_instance(LAMMPS *lmp, const StyleEntry &entry)
{
  const std::string name = entry.name;
  if (strcmp(entry.style, "pair") == 0) {
    auto *map = lmp->force->pair_map;
    if (map->find(name) == map->end()) (*map)[name] = (Force::PairCreator) entry.creator1;
  } else if (strcmp(entry.style, "fix") == 0) {
    auto *map = lmp->modify->fix_map;
    if (map->find(name) == map->end()) (*map)[name] = (Modify::FixCreator) entry.creator2;
  } else if (strcmp(entry.style, "compute") == 0) {
    auto *map = lmp->modify->compute_map;
    if (map->find(name) == map->end()) (*map)[name] = (Modify::ComputeCreator) entry.creator2;
  }
}

}    // namespace

extern "C" void lammpsplugin_init(void *ptr, void *handle, void *regfunc)
{
  auto lmp = (LAMMPS *) ptr;

  // A plugin built against other LAMMPS headers can crash: LAMMPS only logs a note, we refuse.
  // Every rank loads the plugin, so all ranks call error->all() (it throws, nothing registered).
  if (strcmp(lmp->version, DM2_LAMMPS_VERSION) != 0)
    lmp->error->all(FLERR,
                    "DM2 plugin was compiled for LAMMPS version '{}' but is loaded into LAMMPS "
                    "version '{}': rebuild the plugin against this LAMMPS (tools/setup, or "
                    "cmake -DLAMMPS_SOURCE_DIR=<its source tree>)",
                    DM2_LAMMPS_VERSION, lmp->version);

  auto register_plugin = (lammpsplugin_regfunc) regfunc;
  for (const auto &entry : STYLES) {
    lammpsplugin_t plugin;
    plugin.version = DM2_LAMMPS_VERSION;
    plugin.style = entry.style;
    plugin.name = entry.name;
    plugin.info = entry.info;
    plugin.author = "DM2 project";
    if (entry.creator1)
      plugin.creator.v1 = entry.creator1;
    else
      plugin.creator.v2 = entry.creator2;
    plugin.handle = handle;
    (*register_plugin)(&plugin, lmp);
    add_to_instance(lmp, entry);    // a no-op when the registration took
  }
}
