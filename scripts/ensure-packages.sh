#!/usr/bin/env bash
# ensure-packages.sh GROUP...: makes sure the Debian packages (and node) that a build step
# needs are present. As root it installs what is missing; otherwise it names the packages
# to install and stops. Groups: native, wasm, web, browser, fuzz.
set -euo pipefail

declare -A GROUP=(
  [native]="cmake ninja-build g++ libeigen3-dev libspectra-dev libcli11-dev nlohmann-json3-dev libgtest-dev"
  [wasm]="emscripten libeigen3-dev libspectra-dev nlohmann-json3-dev"
  [web]=""
  [browser]="chromium"
  [fuzz]="cmake ninja-build clang libclang-rt-14-dev libeigen3-dev libspectra-dev libcli11-dev nlohmann-json3-dev"
)

missing=()
for g in "$@"; do
  [[ -v GROUP[$g] ]] || { echo "ensure-packages: unknown group '$g'" >&2; exit 2; }
  for p in ${GROUP[$g]}; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
done

need_node=0
for g in "$@"; do [[ $g == web || $g == wasm ]] && need_node=1; done
if (( need_node )); then
  # Vite 8 needs node >= 20.19. Debian 12's own nodejs (18) is too old; install a newer one.
  if ! command -v node >/dev/null 2>&1; then
    missing+=("nodejs" "npm")
  else
    v=$(node -p 'process.versions.node')
    IFS=. read -r major minor _ <<<"$v"
    if (( major < 20 || (major == 20 && minor < 19) )); then
      echo "ensure-packages: node $v found; the web build (Vite 8) needs node >= 20.19." >&2
      echo "  Install a newer Node.js (e.g. from NodeSource or nvm) and rerun." >&2
      exit 1
    fi
  fi
fi

((${#missing[@]} == 0)) && exit 0
# de-duplicate
mapfile -t missing < <(printf '%s\n' "${missing[@]}" | sort -u)
if [[ $(id -u) -ne 0 ]]; then
  echo "ensure-packages: missing Debian packages: ${missing[*]}" >&2
  echo "  Install them with: sudo apt-get install -y ${missing[*]}" >&2
  exit 1
fi
echo "ensure-packages: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -q >&2
apt-get install -y -q -o DPkg::Lock::Timeout=600 --no-install-recommends "${missing[@]}" >&2
