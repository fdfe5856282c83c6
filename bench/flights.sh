# Sourced by the bench scripts: the simulated flights they share.
#
# builtin_flights BIN            prints "scene flight" for every flight of every built-in scene
#                                (parsed from `BIN simulate --list`)
# simulated_flight BIN CACHE SCENE LIGHT FLIGHT
#                                renders the flight once into CACHE/<scene>_<light>_<flight>
#                                (through a .tmp folder, so an interrupted render is redone) and
#                                prints that folder

builtin_flights() {
  local bin=$1 line scene=""
  while IFS= read -r line; do
    if [[ "$line" =~ ^([a-z0-9-]+):\  ]]; then
      scene=${BASH_REMATCH[1]}
    elif [[ "$line" =~ ^\ \ ([a-z0-9-]+)(\ \(default\))?:\  ]]; then
      echo "$scene ${BASH_REMATCH[1]}"
    fi
  done < <("$bin" simulate --list)
}

simulated_flight() {
  local bin=$1 cache=$2 scene=$3 light=$4 flight=$5
  local seq="$cache/${scene}_${light}_${flight}"
  if [[ ! -f "$seq/frames.txt" ]]; then
    echo "$(basename "$0" .sh): simulating $scene $light $flight" >&2
    rm -rf "$seq.tmp"
    "$bin" simulate --scene "$scene" --light "$light" --flight "$flight" --out "$seq.tmp" --quiet >/dev/null || return 1
    mv "$seq.tmp" "$seq" || return 1
  fi
  echo "$seq"
}
