#!/usr/bin/env bash
# Applies .clang-format to every C++ source of the project (in place).
# 'tools/format.sh --check' only reports files that would change.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=(-i)
[ "${1:-}" = "--check" ] && mode=(--dry-run -Werror)
git ls-files '*.h' '*.cc' '*.cpp' '*.hpp' | xargs -r clang-format --style=file "${mode[@]}"
