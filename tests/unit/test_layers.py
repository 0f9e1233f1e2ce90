#!/usr/bin/env python3
"""test_layers: every #include in src/ and include/headingd/, and every call between the
layers' libraries, goes only where the layer rules allow (src/CMakeLists.txt states them).

    test_layers.py --source DIR [--build DIR] [--self-test]

Each forbidden edge is printed as "FORBIDDEN include: FILE:LINE (layer) -> HEADER (layer)"
or "FORBIDDEN call: libheadingd_X.a (layer) uses SYMBOL from libheadingd_Y.a (layer)", and
the test fails. --self-test first runs the include check on a small tree with known
forbidden and allowed edges and fails unless exactly the forbidden ones are named (a check
that cannot fail proves nothing).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

LAYERS = ['base', 'engine', 'calib', 'geo', 'sensor', 'recording', 'sim', 'publish', 'config',
          'daemon', 'cli']

# Narrow faces: a layer may be allowed one of these without the rest of its owner.
FACES = {
    'engine-face': {'headingd/engine/heading.h', 'headingd/engine/motion_input.h'},
    'sensor-bus': {'headingd/sensor/bus.h'},
}

# What each layer may include (and call), besides itself.
ALLOWED = {
    'base': set(),
    'engine': {'base', 'engine-face'},
    'calib': {'engine', 'engine-face', 'base'},
    'geo': {'base'},
    'sensor': {'base', 'sensor-bus'},
    'recording': {'base'},
    'sim': {'base', 'sensor-bus'},
    'publish': {'engine-face', 'base'},
    'config': {'engine', 'engine-face', 'sensor', 'sensor-bus', 'sim', 'geo', 'base'},
    'daemon': {'config', 'publish', 'recording', 'sim', 'sensor', 'sensor-bus', 'geo', 'calib',
               'engine', 'engine-face', 'base'},
    'cli': set(LAYERS) | set(FACES),
    # A face may use base only (it is the part of its layer others may see).
    'engine-face': {'base'},
    'sensor-bus': {'base'},
}

# Library (file name stem after libheadingd_) -> unit.
LIBRARIES = {
    'base': 'base', 'engine_face': 'engine-face', 'engine': 'engine', 'calib': 'calib',
    'geo': 'geo', 'sensor_bus': 'sensor-bus', 'sensor': 'sensor', 'recording': 'recording',
    'sim': 'sim', 'publish_socket': 'publish', 'publish_lcm': 'publish', 'config': 'config',
    'daemon': 'daemon', 'cli': 'cli',
}

INCLUDE_RE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def unit_of(rel):
    """The layer (or face) a source or header belongs to, from its path; None outside."""
    parts = rel.split('/')
    if parts[0] == 'src' and len(parts) > 2:
        layer = parts[1]
    elif parts[:2] == ['include', 'headingd'] and len(parts) > 3:
        layer = parts[2]
        header = '/'.join(parts[1:])
        for face, headers in FACES.items():
            if header in headers:
                return face
    else:
        return None
    return layer if layer in LAYERS else '?' + layer


def may_use(frm, to):
    return frm == to or to in ALLOWED.get(frm, set()) or (frm in FACES and to == frm)


def check_includes(top):
    """Returns (problems, edges checked)."""
    problems = []
    checked = 0
    for root_name in ('src', 'include/headingd'):
        root = os.path.join(top, root_name)
        for dirpath, _, files in os.walk(root):
            for name in sorted(files):
                if not name.endswith(('.c', '.cpp', '.h')):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, top)
                frm = unit_of(rel)
                if frm is None or frm.startswith('?'):
                    problems.append(f'UNKNOWN layer: {rel} is in no layer ({", ".join(LAYERS)})')
                    continue
                with open(path, encoding='utf-8') as f:
                    for lineno, line in enumerate(f, 1):
                        mo = INCLUDE_RE.match(line)
                        if not mo:
                            continue
                        target = mo.group(1)
                        if target.startswith('headingd/'):
                            target_rel = 'include/' + target
                        else:
                            target_rel = os.path.normpath(os.path.join(os.path.dirname(rel), target))
                        if not os.path.exists(os.path.join(top, target_rel)):
                            if target.startswith('headingd/') and not re.match(r'headingd/headingd_\w+\.h$', target):
                                problems.append(f'MISSING include: {rel}:{lineno} -> {target}')
                            continue  # generated (lcm-gen) or a system header in quotes
                        to = unit_of(target_rel)
                        if to is None:
                            continue
                        checked += 1
                        if not may_use(frm, to):
                            problems.append(f'FORBIDDEN include: {rel}:{lineno} ({frm}) -> {target} ({to})')
    return problems, checked


def check_symbols(build):
    """Undefined symbols of each layer library resolved in another: allowed edges only."""
    libs = {}
    for dirpath, _, files in os.walk(os.path.join(build, 'src')):
        for name in files:
            mo = re.match(r'libheadingd_(\w+)\.a$', name)
            if mo and mo.group(1) in LIBRARIES:
                libs[mo.group(1)] = os.path.join(dirpath, name)
    missing = sorted(set(LIBRARIES) - set(libs))
    if missing:
        return [f'MISSING library: libheadingd_{m}.a not in {build}/src (build the tree first)' for m in missing], 0
    defined, undefined = {}, {}
    for lib, path in libs.items():
        out = subprocess.run(['nm', '-g', '--defined-only', path], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            fields = line.split()
            if len(fields) == 3:
                defined.setdefault(fields[2], lib)
        out = subprocess.run(['nm', '-g', '--undefined-only', path], capture_output=True, text=True, check=True).stdout
        undefined[lib] = {line.split()[-1] for line in out.splitlines() if line.strip() and not line.endswith(':')}
    problems = []
    checked = 0
    for lib, symbols in sorted(undefined.items()):
        for sym in sorted(symbols):
            owner = defined.get(sym)
            if owner is None or owner == lib:
                continue
            checked += 1
            frm, to = LIBRARIES[lib], LIBRARIES[owner]
            if not may_use(frm, to):
                problems.append(f'FORBIDDEN call: libheadingd_{lib}.a ({frm}) uses {sym} from libheadingd_{owner}.a ({to})')
    return problems, checked


def self_test():
    files = {
        'include/headingd/base/vec3.h': '',
        'include/headingd/engine/heading.h': '#include "headingd/base/vec3.h"\n',
        'include/headingd/engine/gates.h': '#include "headingd/engine/heading.h"\n',
        'include/headingd/sensor/bus.h': '',
        'include/headingd/sensor/lsm303.h': '#include "headingd/sensor/bus.h"\n',
        'src/base/vec3.c': '#include "headingd/engine/gates.h"\n',                 # forbidden
        'src/publish/lcm/pub.c': '#include "headingd/engine/heading.h"\n#include "headingd/engine/gates.h"\n',
        'src/sim/sim.c': '#include "headingd/sensor/bus.h"\n#include "headingd/sensor/lsm303.h"\n',
        'src/cli/main.c': '#include "headingd/engine/gates.h"\n#include "headingd/nowhere.h"\n',
        'src/widgets/w.c': '',
    }
    expected = {
        'FORBIDDEN include: src/base/vec3.c:1 (base) -> headingd/engine/gates.h (engine)',
        'FORBIDDEN include: src/publish/lcm/pub.c:2 (publish) -> headingd/engine/gates.h (engine)',
        'FORBIDDEN include: src/sim/sim.c:2 (sim) -> headingd/sensor/lsm303.h (sensor)',
        'MISSING include: src/cli/main.c:2 -> headingd/nowhere.h',
        'UNKNOWN layer: src/widgets/w.c is in no layer (' + ', '.join(LAYERS) + ')',
    }
    with tempfile.TemporaryDirectory() as top:
        for rel, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(top, rel)), exist_ok=True)
            with open(os.path.join(top, rel), 'w') as f:
                f.write(text)
        problems, _ = check_includes(top)
    got = set(problems)
    if got != expected:
        print('self-test FAILED: the include check found', sorted(got), 'expected', sorted(expected))
        return False
    print(f'self-test: the include check names exactly the {len(expected)} planted problems')
    return True


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--source', required=True)
    ap.add_argument('--build')
    ap.add_argument('--self-test', action='store_true')
    args = ap.parse_args()
    ok = True
    if args.self_test:
        ok = self_test()
    problems, includes = check_includes(args.source)
    symbols = 0
    if args.build:
        more, symbols = check_symbols(args.build)
        problems += more
    for p in problems:
        print(p)
    print(f'{includes} includes and {symbols} cross-library symbol uses checked, {len(problems)} forbidden')
    if includes == 0 or (args.build and symbols == 0):
        print('nothing was checked: wrong --source or --build?')
        ok = False
    return 0 if ok and not problems else 1


if __name__ == '__main__':
    sys.exit(main())
