#!/usr/bin/python3
"""scripts/setup installs every Debian package the package needs.

The needs are read from the code, not from a list kept beside it:
  - every Python import in scripts/, test/, bench/ and src/ (the standard library, the package's
    own modules and CasADi, which only the benchmark's PyPI comparator uses, left out), the
    message packages that the generated Python messages of msg/*.msg import, and the programs
    that the Python code starts by name (subprocess with a literal command, shutil.which);
  - every find_package, pkg_check_modules / pkg_search_module, find_library and find_program of
    CMakeLists.txt (and cmake/*.cmake), resolved through the build's CMake cache;
  - every dependency of package.xml, and every ROS package that a launch or .test file starts a
    node of.
Each is traced to the file that provides it here (`dpkg -S`), and that Debian package must be in
scripts/setup's PACKAGES, or be brought in by a metapackage listed there (a package with no files
of its own, e.g. imagemagick or ros-base-dev). A failure names the import or call, the file and
line, and the package to add.

  /usr/bin/python3 test/install/test_debian_packages.py [--build-dir .ws/build] [--text]
"""
import ast
import glob
import os
import re
import shutil
import subprocess
import sys
import unittest
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.realpath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PKG = "auv_docking"
PYTHON_DIRS = ("scripts", "test", "bench", "src")
# Only the benchmark's CasADi comparator comes from PyPI (bench/README.md).
PYPI_ONLY = {"casadi"}
# System keys of package.xml (rosdep keys, not ROS packages) and their Debian packages.
ROSDEP_KEYS = {
    "eigen": "libeigen3-dev",
    "ipopt": "coinor-libipopt-dev",
    "yaml-cpp": "libyaml-cpp-dev",
    "libode-dev": "libode-dev",
    "gtest": "libgtest-dev",
    "nlohmann-json-dev": "nlohmann-json3-dev",
    "google-perftools": "libgoogle-perftools-dev",
}
DEBIAN_BIN = "/usr/bin:/usr/sbin:/bin:/sbin"
# Find modules shipped with CMake (cmake-data): the package to list is cmake.
CMAKE_OWN = {"cmake-data": "cmake"}


def build_dir_arg():
    for i, a in enumerate(sys.argv):
        if a == "--build-dir" and i + 1 < len(sys.argv):
            return sys.argv[i + 1]
        if a.startswith("--build-dir="):
            return a.split("=", 1)[1]
    return os.path.join(ROOT, ".ws", "build")


BUILD_DIR = build_dir_arg()


def rel(path):
    return os.path.relpath(path, ROOT)


def setup_packages():
    """The PACKAGES=( ... ) array of scripts/setup, comments removed."""
    path = os.path.join(ROOT, "scripts", "setup")
    with open(path) as f:
        text = f.read()
    m = re.search(r"^PACKAGES=\((.*?)^\)", text, re.S | re.M)
    if not m:
        raise AssertionError("scripts/setup: no PACKAGES=( ... ) array found")
    words = []
    for line in m.group(1).splitlines():
        words += line.split("#", 1)[0].split()
    return words


# ---------------------------------------------------------------------------------------------
# dpkg

def dpkg_owners(paths):
    """{path: [package, ...]} for the paths that an installed Debian package ships (one dpkg
    call). Merged /usr: a file may be registered under /lib or /usr/lib."""
    aliases = {}
    for p in paths:
        cands = {p, os.path.realpath(p)}
        for c in list(cands):
            if c.startswith("/usr/lib/") or c.startswith("/usr/bin/") or c.startswith("/usr/sbin/"):
                cands.add(c[len("/usr"):])
        for c in cands:
            aliases.setdefault(c, set()).add(p)
    out = subprocess.run(["dpkg-query", "-S"] + sorted(aliases), stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True).stdout
    owners = {}
    for line in out.splitlines():
        if line.startswith("diversion ") or ": " not in line:
            continue
        pkgs, path = line.split(": ", 1)
        for orig in aliases.get(path, ()):
            for pk in pkgs.split(", "):
                name = pk.split(":")[0].strip()
                if name not in owners.setdefault(orig, []):
                    owners[orig].append(name)
    return owners


def installed_depends():
    """{package: [names in its Depends and Pre-Depends]} of the installed packages, with the
    virtual packages that installed packages provide replaced by their providers."""
    out = subprocess.run(["dpkg-query", "-W", "-f", "${Package}\t${Depends}, ${Pre-Depends}\t"
                          "${Provides}\t${db:Status-Abbrev}\t${Essential}\n"],
                         stdout=subprocess.PIPE, text=True).stdout
    deps, provides, essential = {}, {}, set()
    for line in out.splitlines():
        name, dep, prov, status, ess = (line.split("\t") + ["", "", "", ""])[:5]
        if not status.startswith("ii"):
            continue
        if ess.strip() == "yes":
            essential.add(name)
        names = []
        for alt in re.split(r"[,|]", dep):
            alt = alt.strip().split(" ")[0].split(":")[0]
            if alt:
                names.append(alt)
        deps[name] = names
        for pv in prov.split(","):
            pv = pv.strip().split(" ")[0]
            if pv:
                provides.setdefault(pv, []).append(name)
    for name, names in deps.items():
        deps[name] = [q for n in names for q in ([n] if n in deps else provides.get(n, [n]))]
    return deps, essential


def is_metapackage(name):
    """True for a package with no files of its own (documentation and its own lists aside)."""
    for arch in ("", ":amd64", ":all"):
        path = "/var/lib/dpkg/info/%s%s.list" % (name, arch)
        if os.path.exists(path):
            break
    else:
        return False
    own = ("/usr/share/doc/", "/usr/share/lintian/", "/usr/share/%s/" % name)
    with open(path) as f:
        for line in f:
            p = line.strip()
            if p and not os.path.isdir(p) and not p.startswith(own):
                return False
    return True


class Packages:
    """What PACKAGES brings in: the listed packages and, through listed metapackages (and the
    metapackages they depend on), the packages those depend on; and Debian's essential packages
    (dpkg, util-linux, ...), which every Debian system has."""

    def __init__(self, listed):
        self.listed = list(listed)
        deps, essential = installed_depends()
        self.via = {p: None for p in self.listed}
        self.via.update({p: "essential" for p in essential if p not in self.via})
        todo = [p for p in self.listed if is_metapackage(p)]
        seen = set(todo)
        while todo:
            meta = todo.pop()
            for d in deps.get(meta, []):
                if d not in self.via:
                    self.via[d] = meta
                if d not in seen and is_metapackage(d):
                    seen.add(d)
                    todo.append(d)

    def covers(self, package):
        return package in self.via


# ---------------------------------------------------------------------------------------------
# The needs, read from the code. Each need: (where, what, how to find the Debian package), where
# is "file:line", what is the import or call as written.

def python_files():
    files = []
    for d in PYTHON_DIRS:
        for dirpath, dirnames, names in os.walk(os.path.join(ROOT, d)):
            dirnames[:] = [n for n in dirnames if n != "__pycache__"]
            for n in sorted(names):
                path = os.path.join(dirpath, n)
                if n.endswith(".py"):
                    files.append(path)
                elif "." not in n and os.path.isfile(path):
                    with open(path, "rb") as f:
                        first = f.readline()
                    if first.startswith(b"#!") and b"python" in first:
                        files.append(path)
    return files


def local_modules(files):
    return {os.path.splitext(os.path.basename(f))[0] for f in files if f.endswith(".py")}


SUBPROCESS_CALLS = {"run", "call", "check_call", "check_output", "Popen"}


def python_needs(files):
    """([(where, module)], [(where, program)]) of every file."""
    modules, programs = [], []
    for path in files:
        with open(path) as f:
            tree = ast.parse(f.read(), path)
        lists = {}  # name = ["prog", ...] assignments, for subprocess.run(name)
        for node in ast.walk(tree):
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.List):
                first = node.value.elts[0] if node.value.elts else None
                if isinstance(first, ast.Constant) and isinstance(first.value, str):
                    for t in node.targets:
                        if isinstance(t, ast.Name):
                            lists.setdefault(t.id, []).append(first.value)
        for node in ast.walk(tree):
            where = "%s:%d" % (rel(path), getattr(node, "lineno", 0))
            if isinstance(node, ast.Import):
                for a in node.names:
                    modules.append((where, a.name))
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                modules.append((where, node.module))
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                owner = node.func.value
                owner = owner.id if isinstance(owner, ast.Name) else None
                if not node.args:
                    continue
                arg = node.args[0]
                if owner == "subprocess" and node.func.attr in SUBPROCESS_CALLS:
                    if isinstance(arg, ast.List) and arg.elts and isinstance(arg.elts[0], ast.Constant) \
                            and isinstance(arg.elts[0].value, str):
                        programs.append((where, arg.elts[0].value))
                    elif isinstance(arg, ast.Name):
                        programs += [(where, p) for p in lists.get(arg.id, [])]
                elif owner == "shutil" and node.func.attr == "which" and \
                        isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    programs.append((where, arg.value))
    return modules, programs


def message_needs():
    """[(where, module)]: the packages of the field types of msg/*.msg (genpy's generated modules
    import them), and genpy itself."""
    needs = []
    for path in sorted(glob.glob(os.path.join(ROOT, "msg", "*.msg"))):
        with open(path) as f:
            for i, line in enumerate(f, 1):
                words = line.split("#", 1)[0].split()
                if len(words) < 2 or "=" in line.split("#", 1)[0]:
                    continue
                typ = words[0]
                where = "%s:%d" % (rel(path), i)
                if typ == "Header":
                    needs.append((where, "std_msgs"))
                elif "/" in typ and typ.split("/")[0] != PKG:
                    needs.append((where, typ.split("/")[0]))
        needs.append(("%s (generated Python message)" % rel(path), "genpy"))
    return needs


def cmake_calls():
    """[(where, command, [args])] of the find_* calls in CMakeLists.txt and cmake/*.cmake."""
    files = [os.path.join(ROOT, "CMakeLists.txt")] + sorted(
        glob.glob(os.path.join(ROOT, "cmake", "**", "*.cmake"), recursive=True))
    calls = []
    pat = re.compile(r"\b(find_package|pkg_check_modules|pkg_search_module|find_library|"
                     r"find_program)\s*\(([^)]*)\)", re.I)
    for path in files:
        if not os.path.exists(path):
            continue
        with open(path) as f:
            text = f.read()
        # Comments out, keeping offsets (so that line numbers stay right).
        code = re.sub(r"#[^\n]*", lambda m: " " * len(m.group(0)), text)
        for m in pat.finditer(code):
            line = code.count("\n", 0, m.start()) + 1
            calls.append(("%s:%d" % (rel(path), line), m.group(1).lower(), m.group(2).split()))
    return calls


def cmake_cache():
    path = os.path.join(BUILD_DIR, "CMakeCache.txt")
    cache = {}
    with open(path) as f:
        for line in f:
            m = re.match(r"^([^#/][^:=]*):[A-Z]+=(.*)$", line.rstrip("\n"))
            if m:
                cache[m.group(1)] = m.group(2)
    return cache


FIND_PACKAGE_KEYWORDS = {"EXACT", "QUIET", "MODULE", "CONFIG", "NO_MODULE", "REQUIRED",
                         "COMPONENTS", "OPTIONAL_COMPONENTS", "NO_POLICY_SCOPE", "GLOBAL",
                         "NAMES", "CONFIGS", "HINTS", "PATHS", "PATH_SUFFIXES"}


def config_file(directory, name):
    for n in ("%sConfig.cmake" % name, "%s-config.cmake" % name.lower(), "%s-config.cmake" % name):
        p = os.path.join(directory, n)
        if os.path.exists(p):
            return p
    return None


def cmake_module(name):
    for d in sorted(glob.glob("/usr/share/cmake*/Modules")):
        p = os.path.join(d, "Find%s.cmake" % name)
        if os.path.exists(p):
            return p
    return None


def pkg_config_file(module):
    r = subprocess.run(["pkg-config", "--variable=pcfiledir", module], stdout=subprocess.PIPE,
                       stderr=subprocess.DEVNULL, text=True)
    if r.returncode != 0 or not r.stdout.strip():
        return None
    return os.path.join(r.stdout.strip(), module + ".pc")


# ---------------------------------------------------------------------------------------------

class DebianPackagesTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.listed = setup_packages()
        cls.packages = Packages(cls.listed)

    def check(self, needs):
        """needs: [(where, what, path or None, hint)]. Fails naming every need whose file no
        installed package ships or whose package PACKAGES does not bring in."""
        owners = dpkg_owners([p for _, _, p, _ in needs if p])
        problems = []
        for where, what, path, hint in needs:
            if path is None:
                problems.append("%s: %s is not installed: scripts/setup does not install it (%s)"
                                % (where, what, hint))
                continue
            pkgs = [CMAKE_OWN.get(p, p) for p in owners.get(path, [])]
            if not pkgs:
                problems.append("%s: %s comes from %s, which no Debian package ships (Debian "
                                "packages only)" % (where, what, path))
            elif not any(self.packages.covers(p) for p in pkgs):
                problems.append("%s: %s comes from Debian package %s (%s), which scripts/setup's "
                                "PACKAGES does not list" % (where, what, " or ".join(pkgs), path))
        self.assertFalse(problems, "\n  " + "\n  ".join(problems))

    def test_packages_array_is_read_and_installed(self):
        self.assertIn("catkin", self.listed)
        self.assertEqual(len(self.listed), len(set(self.listed)),
                         "scripts/setup: a package is listed twice in PACKAGES")
        out = subprocess.run(["dpkg-query", "-W", "-f", "${Package}\t${db:Status-Abbrev}\n"]
                             + self.listed, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                             text=True).stdout
        installed = {l.split("\t")[0] for l in out.splitlines() if l.split("\t")[1].startswith("ii")}
        self.assertEqual([p for p in self.listed if p not in installed], [],
                         "listed in scripts/setup's PACKAGES but not installed: run scripts/setup")

    def test_python_imports(self):
        import importlib.util
        files = python_files()
        self.assertGreater(len(files), 10, "found too few Python files: %s" % files)
        local = local_modules(files)
        modules, _ = python_needs(files)
        modules += message_needs()
        needs, seen = [], set()
        for where, module in modules:
            top = module.split(".")[0]
            if top in sys.stdlib_module_names or top in PYPI_ONLY or top in local or top == PKG:
                continue
            try:
                spec = importlib.util.find_spec(top)
            except (ImportError, ValueError):
                spec = None
            path = None
            if spec is not None:
                path = spec.origin if spec.origin not in (None, "namespace") else \
                    next(iter(glob.glob(os.path.join(list(spec.submodule_search_locations)[0],
                                                     "*.py"))), None)
            key = (where, top)
            if key not in seen:
                seen.add(key)
                needs.append((where, "import %s" % module, path,
                              "e.g. python3-%s" % top.lower().replace("_", "-")))
        self.assertTrue(any(w.startswith("test/ros/") for w, *_ in needs),
                        "no imports of test/ros read")
        self.check(needs)

    def test_programs_started_by_python(self):
        _, programs = python_needs(python_files())
        self.assertTrue(programs, "no subprocess programs found")
        needs = []
        for where, prog in programs:
            # Where Debian installs programs: a program of the same name earlier on a user's PATH
            # (/usr/local/bin, ~/bin) does not tell what a fresh machine gets.
            path = shutil.which(prog, path=DEBIAN_BIN)
            needs.append((where, "program %s" % prog, path, "no %s in %s" % (prog, DEBIAN_BIN)))
        self.check(needs)

    def test_cmake_finds(self):
        calls = cmake_calls()
        self.assertTrue(any(c == "find_package" for _, c, _ in calls), "no find_package read")
        cache = cmake_cache()
        needs, notes = [], []
        for where, cmd, args in calls:
            if any("${" in a for a in args):
                self.fail("%s: %s(%s): arguments with variables cannot be traced; name the "
                          "package literally" % (where, cmd, " ".join(args)))
            required = "REQUIRED" in args
            if cmd == "find_package":
                name = args[0]
                comps, mode = [], False
                for a in args[1:]:
                    if a in ("COMPONENTS", "OPTIONAL_COMPONENTS", "REQUIRED"):
                        mode = True  # components follow (find_package(Qt5 REQUIRED Widgets))
                    elif a in FIND_PACKAGE_KEYWORDS:
                        mode = False
                    elif mode and not re.match(r"^[0-9.]+$", a):
                        comps.append(a)
                targets = [(name, name)] + [(c, c) for c in comps]
                own = cache.get("%s_DIR" % name)
                for label, n in targets:
                    d = cache.get("%s_DIR" % n) or (cache.get("%s%s_DIR" % (name, n)) if n != name else None)
                    what = "find_package(%s)" % label if n == name else \
                        "find_package(%s COMPONENTS %s)" % (name, label)
                    if n != name and not d and own and not own.endswith("-NOTFOUND"):
                        # A component of the package's own config (OpenCV's modules), not a
                        # config of its own (Qt5's): the package's config file covers it.
                        continue
                    if d and not d.endswith("-NOTFOUND"):
                        cfg = config_file(d, n) or config_file(d, name + n)
                        needs.append((where, what, cfg, "config file in %s" % d))
                    elif n == name and cmake_module(name):
                        needs.append((where, what, cmake_module(name), "CMake module"))
                        if name == "PkgConfig":
                            exe = cache.get("PKG_CONFIG_EXECUTABLE")
                            needs.append((where, "pkg-config for find_package(PkgConfig)",
                                          exe if exe and os.path.exists(exe) else None, "pkg-config"))
                    elif required:
                        needs.append((where, what, None, "not in the CMake cache of %s" % BUILD_DIR))
                    else:
                        notes.append("%s: %s not found here (optional)" % (where, what))
            elif cmd in ("pkg_check_modules", "pkg_search_module"):
                mods = [a for a in args[1:] if a not in ("REQUIRED", "QUIET", "IMPORTED_TARGET",
                                                         "GLOBAL", "NO_CMAKE_PATH",
                                                         "NO_CMAKE_ENVIRONMENT_PATH")]
                for m in mods:
                    m = re.split(r"[<>=]", m)[0]
                    pc = pkg_config_file(m)
                    if pc or required:
                        needs.append((where, "%s(%s %s)" % (cmd, args[0], m), pc, "no %s.pc" % m))
                    else:
                        notes.append("%s: pkg-config module %s not found here (optional)" % (where, m))
            else:  # find_library / find_program: the result is the cache variable
                var = args[0]
                val = cache.get(var, "")
                what = "%s(%s)" % (cmd, " ".join(args))
                if val and not val.endswith("-NOTFOUND") and os.path.exists(val):
                    needs.append((where, what, val, ""))
                elif required:
                    needs.append((where, what, None, "%s not found" % var))
                else:
                    notes.append("%s: %s not found here (optional)" % (where, what))
        for n in notes:
            print("[debian_packages] note:", n)
        self.check(needs)

    def test_package_xml_and_launch_dependencies(self):
        needs = []
        path = os.path.join(ROOT, "package.xml")
        with open(path) as f:
            lines = f.read().splitlines()
        root = ET.parse(path).getroot()
        keys = []
        for el in root:
            if el.tag.endswith("depend") and el.text:
                key = el.text.strip()
                line = next((i for i, l in enumerate(lines, 1) if ">%s<" % key in l), 0)
                keys.append(("package.xml:%d" % line, "<%s>%s" % (el.tag, key), key))
        self.assertGreater(len(keys), 5, "package.xml: too few dependencies read")
        launch_files = sorted(glob.glob(os.path.join(ROOT, "launch", "*.launch")) +
                              glob.glob(os.path.join(ROOT, "test", "**", "*.test"), recursive=True))
        for lf in launch_files:
            with open(lf) as f:
                for i, l in enumerate(f, 1):
                    for m in re.finditer(r"<(node|test)\b[^>]*\bpkg=\"([^\"$]+)\"", l):
                        if m.group(2) != PKG:
                            keys.append(("%s:%d" % (rel(lf), i), "<%s pkg=%s>" % m.groups(), m.group(2)))
            # roslaunch (and rostest for .test files) run them.
            keys.append((rel(lf), "roslaunch", "roslaunch"))
            if lf.endswith(".test"):
                keys.append((rel(lf), "rostest", "rostest"))
        sys_needs, ros_needs = [], []
        for where, what, key in keys:
            manifest = "/usr/share/%s/package.xml" % key
            if key in ROSDEP_KEYS:
                sys_needs.append((where, what, ROSDEP_KEYS[key]))
            elif os.path.exists(manifest):
                ros_needs.append((where, what, manifest, "ROS package %s" % key))
            else:
                ros_needs.append((where, what, None, "no ROS package %s in /usr/share and no entry "
                                  "for it in ROSDEP_KEYS of %s" % (key, rel(__file__))))
        problems = ["%s: %s needs Debian package %s, which scripts/setup's PACKAGES does not list"
                    % (w, what, p) for w, what, p in sys_needs if not self.packages.covers(p)]
        self.assertFalse(problems, "\n  " + "\n  ".join(problems))
        self.check(ros_needs)


if __name__ == "__main__":
    if "--text" in sys.argv:
        unittest.main(argv=[sys.argv[0], "-v"])
    else:
        import rosunit
        rosunit.unitrun(PKG, "debian_packages", DebianPackagesTest, sys.argv)
