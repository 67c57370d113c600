/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: parsing of command arguments shared by the styles.
   A number that is not one, or is not finite, is refused with a message that
   names the command and the argument (utils::numeric only names the text).
------------------------------------------------------------------------- */

#ifndef LMP_DM2_ARGS_H
#define LMP_DM2_ARGS_H

#include "error.h"
#include "lammps.h"
#include "utils.h"

#include <cmath>
#include <set>
#include <string>

namespace LAMMPS_NS {
namespace DM2Args {

  // the value of argument `name` of command `cmd`: a finite floating-point number
  inline double number(const std::string &file, int line, LAMMPS *lmp, const std::string &cmd,
                       const std::string &name, const char *str)
  {
    const std::string s = str ? str : "";
    if (!utils::is_double(s))
      lmp->error->all(file, line, "{} {} must be a number, got '{}'", cmd, name, s);
    const double v = std::strtod(s.c_str(), nullptr);
    if (!std::isfinite(v))
      lmp->error->all(file, line, "{} {} must be a finite number, got '{}'", cmd, name, s);
    return v;
  }

  // keywords given once each: an error naming a keyword given again
  struct Once {
    std::set<std::string> seen;
    void check(const std::string &file, int line, LAMMPS *lmp, const std::string &cmd,
               const std::string &key)
    {
      if (!seen.insert(key).second)
        lmp->error->all(file, line, "{} keyword {} given twice: give each keyword once", cmd,
                        key);
    }
  };

}    // namespace DM2Args
}    // namespace LAMMPS_NS

#endif
