# Sourced by the scripts: puts cmake (and pkg-config) on PATH, installing
# them with pip into .venv-tools when the machine has none.
need=""
command -v cmake >/dev/null 2>&1 || [ -x .venv-tools/bin/cmake ] || need="$need cmake>=3.16"
command -v pkg-config >/dev/null 2>&1 || [ -x .venv-tools/bin/pkg-config ] || need="$need pkgconf"
if [ -n "$need" ]; then
  echo "installing with pip into .venv-tools:$need"
  [ -x .venv-tools/bin/pip ] || python3 -m venv .venv-tools
  # shellcheck disable=SC2086
  .venv-tools/bin/pip install --quiet $need
fi
if [ -x .venv-tools/bin/pkgconf ] && [ ! -e .venv-tools/bin/pkg-config ]; then
  ln -s pkgconf .venv-tools/bin/pkg-config
fi
export PATH="$PWD/.venv-tools/bin:$PATH"
