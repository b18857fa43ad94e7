#!/usr/bin/env bash
# Installs what Ashlar needs on Debian 12 and skips whatever is already there.
# Safe to run again: it changes nothing when the machine is already set up.
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian packages, and why each is needed:
#   mesa-vulkan-drivers     lavapipe, Vulkan on the CPU (libvulkan_lvp.so)
#   libvulkan1              the Vulkan loader (libvulkan.so.1), loaded by ash at run time
#   vulkan-validationlayers VK_LAYER_KHRONOS_validation, on in every test
#   vulkan-tools            vulkaninfo, for checking a machine by hand
#   libshaderc-dev          shaderc's own static archive (GLSL -> SPIR-V at build time)
#   glslang-dev             glslang's static archives, which shaderc needs
#   spirv-tools             SPIRV-Tools' static archives, which shaderc needs
packages=(mesa-vulkan-drivers libvulkan1 vulkan-validationlayers vulkan-tools
          libshaderc-dev glslang-dev spirv-tools)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: Debian packages present"
fi

# Debian's libshaderc_combined.a holds only shaderc's own objects, without glslang and
# SPIRV-Tools, so linking it fails; its libshaderc.so has undefined glslang symbols too.
# Merging the static archives into one real combined archive links in seconds, where the
# shaderc crate's build-from-source fallback costs ~9 minutes per fresh clone.
# .cargo/config.toml points SHADERC_LIB_DIR here.
lib=/usr/lib/x86_64-linux-gnu
out=.build/shaderc
archive="$out/libshaderc_combined.a"
parts=(libshaderc_combined.a libglslang.a libMachineIndependent.a libGenericCodeGen.a
       libOSDependent.a libOGLCompiler.a libSPIRV.a libHLSL.a
       libglslang-default-resource-limits.a libSPIRV-Tools-opt.a libSPIRV-Tools.a)
if [ -s "$archive" ]; then
  echo "setup: $archive present"
else
  mkdir -p "$out"
  {
    echo "CREATE $archive"
    for a in "${parts[@]}"; do
      [ -f "$lib/$a" ] || { echo "setup: $lib/$a is missing (is glslang-dev/spirv-tools installed?)" >&2; exit 1; }
      echo "ADDLIB $lib/$a"
    done
    echo "SAVE"
    echo "END"
  } | ar -M
  echo "setup: wrote $archive"
fi

# A real Vulkan device must be there, or nothing can render.
if ! ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1; then
  echo "setup: no Vulkan driver manifest in /usr/share/vulkan/icd.d" >&2
  exit 1
fi
