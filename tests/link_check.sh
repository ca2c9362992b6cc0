#!/bin/sh
# The shared libraries each program loads directly (its ELF NEEDED entries), checked against
# the simulator's: link_check.sh CORE... --simulator SIM...
# Every CORE program (the unit tests of common, control, perception and io) must load none of
# MuJoCo, EGL, OSMesa or GL; every SIM program must load MuJoCo, which shows that the check
# reads what it should.
set -u
pattern='libmujoco|libEGL|libOSMesa|libGL\.|libGLX|libOpenGL'
status=0
side=core
for program in "$@"; do
  if [ "$program" = "--simulator" ]; then side=simulator; continue; fi
  needed=$(readelf -d "$program" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
  if [ -z "$needed" ]; then echo "$program: no NEEDED entries read"; status=1; continue; fi
  found=$(echo "$needed" | grep -E "$pattern" | tr '\n' ' ')
  if [ "$side" = core ] && [ -n "$found" ]; then
    echo "$program loads the simulator's $found"; status=1
  elif [ "$side" = simulator ] && ! echo "$needed" | grep -q libmujoco; then
    echo "$program does not load MuJoCo: the check reads nothing"; status=1
  else
    echo "$program: $side, as it should be"
  fi
done
exit $status
