# Sourced by the scripts that configure build trees. They build with Ninja: it keeps both
# cores busy across the libraries' boundaries, where Make waits for each library to finish.
# A tree configured earlier with another generator is configured afresh (its objects stay;
# ccache serves what did not change).
use_ninja() {
  export CMAKE_GENERATOR=Ninja
  local cache=$1/CMakeCache.txt
  if [ -f "$cache" ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$cache"; then
    echo "$1 was configured for another generator; configuring it again for Ninja" >&2
    rm -rf "$cache" "$1/CMakeFiles"
  fi
}
