#!/bin/sh
# lcm-spy with armenv's types on its classpath, so it decodes every armenv channel
# (ARMENV/<server>/..., ARMENV_ANNOUNCE). Needs a JRE, LCM's lcm.jar (Debian: liblcm-java) and
# the jar the build makes when a JDK is present (build/lcm_types/armenv_msgs.jar;
# ARMENV_BUILD_DIR overrides the build folder). Arguments go to lcm-spy (e.g. --lcm-url URL);
# the bus is $LCM_DEFAULT_URL otherwise.
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
TYPES="$BUILD/lcm_types/armenv_msgs.jar"
LCM_JAR=""
for j in /usr/share/java/lcm.jar /usr/local/share/java/lcm.jar; do
  [ -f "$j" ] && LCM_JAR="$j" && break
done
command -v java > /dev/null 2>&1 || { echo "lcm-spy.sh: no java (install a JRE, e.g. default-jre-headless)" >&2; exit 1; }
[ -n "$LCM_JAR" ] || { echo "lcm-spy.sh: no lcm.jar (install liblcm-java)" >&2; exit 1; }
[ -f "$TYPES" ] || { echo "lcm-spy.sh: no $TYPES (build with a JDK and liblcm-java present)" >&2; exit 1; }
CP="$LCM_JAR:$TYPES"
# lcm-spy's charts use jchart2d when it is installed
[ -f /usr/share/java/jchart2d.jar ] && CP="$CP:/usr/share/java/jchart2d.jar"
# --print-classpath: say what lcm-spy would load (for checking the set-up without a display)
if [ "${1:-}" = "--print-classpath" ]; then
  echo "$CP"
  exit 0
fi
exec java -Djava.net.preferIPv4Stack=true -Xmx128m -cp "$CP" lcm.spy.Spy "$@"
