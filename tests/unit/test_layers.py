#!/usr/bin/env python3
"""test_layers: every #include in src/ and include/headingd/, and every call between the
layers' libraries, goes only where the layer rules allow (src/CMakeLists.txt states them),
and no two modules depend on each other, directly or in a circle (a module is X.c with its
X.h; X depends on Y when X.c or X.h includes Y.h).

    test_layers.py --source DIR [--build DIR] [--self-test]

Each forbidden edge is printed as "FORBIDDEN include: FILE:LINE (layer) -> HEADER (layer)"
or "FORBIDDEN call: libheadingd_X.a (layer) uses SYMBOL from libheadingd_Y.a (layer)", each
circle as "CIRCLE: a -> b -> a" with the includes that make it, and the test fails. --self-test first runs the include check on a small tree with known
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

# Library -> the folder under src/ of its sources (for module names).
LIBRARY_DIRS = {'engine_face': 'engine', 'sensor_bus': 'sensor', 'publish_socket': 'publish/socket',
                'publish_lcm': 'publish/lcm'}

# Library (file name stem after libheadingd_) -> unit.
LIBRARIES = {
    'base': 'base', 'engine_face': 'engine-face', 'engine': 'engine', 'calib': 'calib',
    'geo': 'geo', 'sensor_bus': 'sensor-bus', 'sensor': 'sensor', 'recording': 'recording',
    'sim': 'sim', 'publish_socket': 'publish', 'publish_lcm': 'publish', 'config': 'config',
    'daemon': 'daemon', 'cli': 'cli',
}

NM_LINE_RE = re.compile(r'^.*?\.a:([^:]+):\s*(?:[0-9a-fA-F]+\s+)?([A-Za-z])\s+(\S+)$')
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


def module_of(rel):
    """'daemon/daemon_state' for src/daemon/daemon_state.c and its header."""
    parts = rel.split('/')
    inner = parts[1:] if parts[0] == 'src' else parts[2:]
    return os.path.splitext('/'.join(inner))[0]


def find_circles(edges):
    """Strongly connected components of more than one module (Tarjan), each as a list."""
    graph = {}
    for (a, b) in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index, low, stack, on_stack, circles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return circles


def check_includes(top):
    """Returns (problems, edges checked)."""
    problems = []
    checked = 0
    edges = {}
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
                        a, b = module_of(rel), module_of(target_rel)
                        if a != b:
                            edges.setdefault((a, b), f'{rel}:{lineno}')
    return problems, checked, edges


def check_circles(edges):
    """edges: (module, module) -> where it comes from (an include line or a symbol)."""
    problems = []
    for circle in find_circles(edges):
        members = set(circle)
        why = sorted(f'{edges[e]} -> {e[1]}' for e in edges if e[0] in members and e[1] in members)
        problems.append(f'CIRCLE: {" <-> ".join(circle)} ({"; ".join(why)})')
    return problems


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
        return [f'MISSING library: libheadingd_{m}.a not in {build}/src (build the tree first)' for m in missing], 0, {}
    defined, undefined = {}, {}
    module_defined, module_undefined = {}, {}
    for lib, path in libs.items():
        folder = LIBRARY_DIRS.get(lib, lib)
        # nm -A: "archive:member.c.o:ADDRESS TYPE SYMBOL" or "archive:member.c.o:   U SYMBOL"
        out = subprocess.run(['nm', '-A', '-g', path], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            mo = NM_LINE_RE.match(line)
            if not mo:
                continue
            member, kind, sym = mo.groups()
            module = folder + '/' + re.sub(r'\.(c|cpp)\.o$', '', member)
            if kind == 'U':
                undefined.setdefault(lib, set()).add(sym)
                module_undefined.setdefault(module, set()).add(sym)
            elif kind not in 'wvW':
                defined.setdefault(sym, lib)
                module_defined.setdefault(sym, module)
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
    edges = {}
    for module, symbols in module_undefined.items():
        for sym in sorted(symbols):
            owner = module_defined.get(sym)
            if owner and owner != module:
                edges.setdefault((module, owner), f'{module} calls {sym}')
    return problems, checked, edges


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
        # a circle inside one layer: allowed by the layer rules, still refused
        'include/headingd/config/loader.h': '',
        'include/headingd/config/keys.h': '',
        'src/config/loader.c': '#include "headingd/config/loader.h"\n#include "headingd/config/keys.h"\n',
        'src/config/keys.c': '#include "headingd/config/keys.h"\n#include "headingd/config/loader.h"\n',
    }
    expected = {
        'FORBIDDEN include: src/base/vec3.c:1 (base) -> headingd/engine/gates.h (engine)',
        'FORBIDDEN include: src/publish/lcm/pub.c:2 (publish) -> headingd/engine/gates.h (engine)',
        'FORBIDDEN include: src/sim/sim.c:2 (sim) -> headingd/sensor/lsm303.h (sensor)',
        'MISSING include: src/cli/main.c:2 -> headingd/nowhere.h',
        'UNKNOWN layer: src/widgets/w.c is in no layer (' + ', '.join(LAYERS) + ')',
        'CIRCLE: config/keys <-> config/loader (src/config/keys.c:2 -> config/loader; '
        'src/config/loader.c:2 -> config/keys)',
        'CIRCLE: base/vec3 <-> engine/gates <-> engine/heading (include/headingd/engine/gates.h:1 -> '
        'engine/heading; include/headingd/engine/heading.h:1 -> base/vec3; src/base/vec3.c:1 -> engine/gates)',
    }
    with tempfile.TemporaryDirectory() as top:
        for rel, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(top, rel)), exist_ok=True)
            with open(os.path.join(top, rel), 'w') as f:
                f.write(text)
        problems, _, edges = check_includes(top)
    got = set(problems + check_circles(edges))
    if got != expected:
        print('self-test FAILED: the include check found', sorted(got), 'expected', sorted(expected))
        return False
    print(f'self-test: the include check names exactly the {len(expected)} planted problems')
    return self_test_symbols()


def self_test_symbols():
    """The symbol check on tiny libraries: base calling the engine is forbidden, two config
    modules calling each other are a circle, the engine calling base is fine."""
    sources = {
        'base': {'vec3': 'int engine_step(void); int vec3_dot(void) { return engine_step(); }\n'},
        'engine': {'engine': 'int vec3_dot(void); int engine_step(void) { return 1; } int engine_use(void) { return vec3_dot(); }\n'},
        'config': {'loader': 'int keys_find(void); int loader_load(void) { return keys_find(); }\n',
                   'keys': 'int loader_load(void); int keys_find(void) { return 0; } int keys_load(void) { return loader_load(); }\n'},
    }
    expected = {
        'FORBIDDEN call: libheadingd_base.a (base) uses engine_step from libheadingd_engine.a (engine)',
        'CIRCLE: base/vec3 <-> engine/engine (base/vec3 calls engine_step -> engine/engine; '
        'engine/engine calls vec3_dot -> base/vec3)',
        'CIRCLE: config/keys <-> config/loader (config/keys calls loader_load -> config/loader; '
        'config/loader calls keys_find -> config/keys)',
    }
    with tempfile.TemporaryDirectory() as build:
        os.makedirs(os.path.join(build, 'src'))
        for lib in LIBRARIES:
            objects = []
            for module, text in sources.get(lib, {'empty': 'int headingd_self_test_%s;\n' % lib}).items():
                c = os.path.join(build, f'{module}.c')
                with open(c, 'w') as f:
                    f.write(text)
                obj = os.path.join(build, f'{module}.c.o')
                subprocess.run(['cc', '-c', c, '-o', obj], check=True)
                objects.append(obj)
            subprocess.run(['ar', 'rcs', os.path.join(build, 'src', f'libheadingd_{lib}.a')] + objects, check=True)
            for obj in objects:
                os.remove(obj)
        problems, checked, edges = check_symbols(build)
    got = set(problems + check_circles(edges))
    if got != expected or checked == 0:
        print('self-test FAILED: the symbol check found', sorted(got), 'expected', sorted(expected))
        return False
    print(f'self-test: the symbol check names exactly the {len(expected)} planted problems')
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
    problems, includes, edges = check_includes(args.source)
    symbols = 0
    if args.build:
        more, symbols, call_edges = check_symbols(args.build)
        problems += more
        for e, why in call_edges.items():
            edges.setdefault(e, why)
    problems += check_circles(edges)
    for p in problems:
        print(p)
    print(f'{includes} includes and {symbols} cross-library symbol uses checked, {len(problems)} forbidden')
    if includes == 0 or (args.build and symbols == 0):
        print('nothing was checked: wrong --source or --build?')
        ok = False
    return 0 if ok and not problems else 1


if __name__ == '__main__':
    sys.exit(main())
