"""Bad values of every option kind, as hypothesis strategies (imported like ``cli_run``).

``BAD[kind]`` lists ``(class, strategy)``: the class names what is wrong (zero, negative, nan,
+inf, huge, tiny, empty, a file where a directory is expected, ...) and the strategy draws the
text a user would type. Texts may hold placeholders filled in per workspace:

    {file}      an existing regular file (not a dataset, not ONNX, not YAML)
    {dir}       an existing empty directory
    {missing}   a path where nothing exists
    {badyaml}   a file of malformed YAML
    {dataset}   a committed dataset (must stay byte-identical)
    {teacher}   the shipped teacher policy file
    {estimator} the shipped estimator file
    {ws}        the workspace (the command's working directory)

``VALID[kind]`` is a good value, used to fill an option the command requires.
"""

import string

from hypothesis import strategies as st

from paint_data.cli import options as k
from paint_data.sim.scene import MAX_ROBOTS
from paint_data.task import CONTROL_DT_S
from paint_data.validation import (
    MAX_COUNT,
    MAX_ENVS,
    MAX_EPISODE_S,
    MAX_HISTORY,
    MAX_MASS_KG,
    MAX_SEED,
    MAX_WORKERS,
)

LETTERS = st.text(string.ascii_letters, min_size=1, max_size=12)
NAN = st.sampled_from(["nan", "NaN", "-nan"])
POS_INF = st.sampled_from(["inf", "Infinity", "1e400"])
NEG_INF = st.sampled_from(["-inf", "-Infinity", "-1e400"])
EMPTY = st.just("")


def _floats(low, high, **kw):
    return st.floats(low, high, allow_nan=False, allow_infinity=False, **kw).map(repr)


def _whole(low, maximum):
    return [("zero", st.just("0"))] * (low > 0) + [
        ("negative", st.integers(-10**12, -1).map(str)),
        ("huge", st.integers(maximum + 1, 10**30).map(str)),
        ("fraction", _floats(0.01, 1e6).filter(lambda t: not float(t).is_integer())),
        ("nan", NAN), ("+inf", POS_INF),
        ("empty", EMPTY), ("text", LETTERS)]


def _duration(minimum):
    return [("zero", st.sampled_from(["0", "0.0", "-0.0"])),
            ("negative", _floats(-1e300, -1e-300)),
            ("nan", NAN), ("+inf", POS_INF), ("-inf", NEG_INF),
            ("huge", _floats(MAX_EPISODE_S * 1.001, 1e300)),
            ("tiny", _floats(0.0, minimum, exclude_min=True, exclude_max=True)),
            ("empty", EMPTY), ("text", LETTERS)]


def _number(minimum, maximum, above):
    zero = [("zero", st.just("0"))] if above else []
    return zero + [("negative", _floats(-1e300, -1e-300)),
                   ("nan", NAN), ("+inf", POS_INF), ("-inf", NEG_INF),
                   ("huge", _floats(maximum * 1.001, 1e300)),
                   ("empty", EMPTY), ("text", LETTERS)]


MASS = [("negative", _floats(-1e300, -1e-300)), ("nan", NAN), ("+inf", POS_INF),
        ("-inf", NEG_INF), ("huge", _floats(MAX_MASS_KG * 1.001, 1e300)),
        ("empty", EMPTY), ("text", LETTERS)]


def _choice(names):
    return [("empty", EMPTY),
            ("unknown", LETTERS.filter(lambda t: t not in names)),
            ("wrong case", st.sampled_from([n.upper() for n in names]))]


ON_FILE_PATHS = [  # an input file expected
    ("empty", EMPTY), ("missing", st.just("{missing}")),
    ("directory for a file", st.just("{dir}")),
    ("inside a file", st.sampled_from(["{file}/x.onnx", "{file}/a/b.onnx"])),
]
ON_DIR_PATHS = [  # an input directory expected
    ("empty", EMPTY), ("missing", st.just("{missing}")),
    ("file for a directory", st.just("{file}")), ("inside a file", st.just("{file}/x")),
]
ENVS_LIST = [("zero", st.just("0")), ("negative", st.integers(-10**6, -1).map("1,{}".format)),
             ("huge", st.integers(MAX_ENVS + 1, 10**30).map(str)),
             ("fraction", st.just("1.5")), ("nan", NAN), ("empty", EMPTY),
             ("empty item", st.just("1,,64")), ("text", LETTERS)]

BAD = {
    k.COUNT: _whole(1, MAX_COUNT),
    k.COUNT_OR_ZERO: _whole(0, MAX_COUNT),
    k.ENVS: _whole(1, MAX_ENVS),
    k.ENVS_OR_ZERO: _whole(0, MAX_ENVS),
    k.WORKERS: _whole(1, MAX_WORKERS),
    k.HISTORY: _whole(1, MAX_HISTORY),
    k.ROBOTS: _whole(1, MAX_ROBOTS),
    k.ROBOT_VIEW: [("negative", st.just("-1")), ("too many", st.sampled_from(["4", "9"])),
                   ("fraction", st.just("1.5")), ("empty", EMPTY), ("text", LETTERS.filter(
                       lambda t: t != "all"))],
    k.SEED: _whole(0, MAX_SEED),
    k.ENVS_LIST: ENVS_LIST,
    k.DURATION: _duration(CONTROL_DT_S),
    k.SALIENCY_DURATION: _duration(3.0),
    k.MASS: MASS,
    k.MASS_RANGE: [
        ("negative", _floats(-1e300, -1e-300).map("{},5".format)),
        ("nan", NAN.map("{},5".format)), ("+inf", POS_INF.map("1,{}".format)),
        ("huge", _floats(MAX_MASS_KG * 1.001, 1e300).map("1,{}".format)),
        ("reversed", st.just("5,1")), ("one value", st.just("3")),
        ("three values", st.just("1,2,3")), ("empty", EMPTY), ("text", LETTERS)],
    k.MASS_LIST: [
        ("negative", _floats(-1e300, -1e-300).map("2,{}".format)),
        ("nan", NAN.map("2,{}".format)), ("+inf", POS_INF), ("-inf", NEG_INF),
        ("huge", _floats(MAX_MASS_KG * 1.001, 1e300)),
        ("empty", EMPTY), ("empty item", st.just("2,,8")), ("text", LETTERS)],
    k.LINK_MASS_SCALE: _number(0.0, 10.0, above=True),
    k.KL_WEIGHT: _number(0.0, 1000.0, above=False),
    k.TERRAIN: _choice(("flat", "rough", "steps")),
    k.PAYLOAD: _choice(("short", "long", "desk", "sofa", "barrel")),
    k.PROFILE: _choice(("ramp-hold-ramp", "sequential-steps", "random-steps")),
    k.PARTNER: _choice(("scripted", "impedance-leader", "human-walker", "robot-leader")),
    k.EMBODIMENT: _choice(("arm", "legs")),
    k.ESTIMATOR_MODE: _choice(("drive", "observe")),
    k.REPRODUCE_PROFILE: _choice(("smoke", "full")),
    k.TEACHER_SOURCE: _choice(("shipped", "chain")),
    k.STAGE_LIST: [("empty", EMPTY), ("unknown", LETTERS.filter(lambda t: t != "table2")),
                   ("empty item", st.just("table2,,dataset"))],
    k.BACKEND: _choice(("local", "ray")),
    k.ESTIMATOR_KIND: _choice(("mlp", "ridge", "analytic")),
    k.OBJECTIVE: _choice(("kl", "mse")),
    k.TEAM_EMBODIMENTS: [("empty", EMPTY), ("one robot", st.just("arm")),
                         ("unknown", st.sampled_from(["arm,wheels", "legs,", "arm,,legs"]))],
    k.FORMATS: [("empty", EMPTY), ("unknown", st.sampled_from(["csv", "lerobot,csv", "hdf5"])),
                ("no lerobot", st.just("mcap")), ("separators only", st.just(",,"))],
    k.POLICY: [("empty", EMPTY),
               ("unknown", LETTERS.filter(lambda t: t not in ("zero", "admittance"))),
               ("missing file", st.just("teacher:{missing}")),
               ("directory for a file", st.just("teacher:{dir}")),
               ("not ONNX", st.just("teacher:{file}")),
               ("inside a file", st.just("student:{file}/x.onnx")),
               ("wrong kind of policy", st.just("student:{teacher}"))],
    k.POLICY_FILE: ON_FILE_PATHS + [("not ONNX", st.just("{file}")),
                                    ("an estimator, not a policy", st.just("{estimator}"))],
    k.ESTIMATOR_FILE: ON_FILE_PATHS + [("not ONNX", st.just("{file}")),
                                       ("a policy, not an estimator", st.just("{teacher}"))],
    k.DATASET: ON_DIR_PATHS[:3] + [("directory without a dataset", st.just("{dir}"))]
    + ON_DIR_PATHS[3:],
    k.INPUT_DIR: ON_DIR_PATHS,
    k.CONFIG_FILE: [("empty", EMPTY), ("missing", st.just("{missing}.yaml")),
                    ("directory for a file", st.just("{dir}")),
                    ("inside a file", st.just("{file}/x.yaml")),
                    ("malformed YAML", st.just("{badyaml}"))],
    k.OUTPUT_DIR: [("empty", EMPTY), ("file for a directory", st.just("{file}")),
                   ("inside a file", st.sampled_from(["{file}/x", "{file}/a/b/c"])),
                   ("holds a dataset", st.just("{dataset}"))],
    k.DATASET_OUT: [("empty", EMPTY), ("file for a directory", st.just("{file}")),
                    ("inside a file", st.sampled_from(["{file}/x", "{file}/a/b/c"])),
                    ("holds a dataset (no --resume)", st.just("{dataset}"))],
    k.OUTPUT_FILE: [("empty", EMPTY), ("directory for a file", st.just("{dir}")),
                    ("inside a file", st.sampled_from(["{file}/x.out", "{file}/a/b.out"]))],
    k.REPO_ID: [("empty", EMPTY), ("no slash", LETTERS),
                ("three parts", st.just("org/name/extra")),
                ("space", st.just("my org/name")), ("leading slash", st.just("/name")),
                ("double dash", st.just("org/na--me"))],
    k.TEXT: [],  # any text is a title
    k.CAMERA: _choice(("follow", "top", "side")),
    k.FRAME_SIZE: [("zero", st.just("0x0")), ("negative", st.just("-640x480")),
                   ("tiny", st.integers(1, 15).map("{0}x{0}".format)),
                   ("huge", st.integers(4097, 10**9).map("{}x480".format)),
                   ("one number", st.just("640")), ("empty", EMPTY), ("text", LETTERS)],
    k.FRAME_RATE: _whole(1, 50) + [("not a divisor of 50", st.sampled_from(["3", "7", "30"]))],
    k.EPISODE_INDEX: _whole(0, MAX_COUNT),
    k.EPISODE_LIST: [("negative", st.integers(-10**6, -1).map("0,{}".format)),
                     ("huge", st.integers(MAX_COUNT + 1, 10**30).map(str)),
                     ("fraction", st.just("1.5")), ("nan", NAN), ("empty", EMPTY),
                     ("empty item", st.just("0,,2")), ("text", LETTERS)],
}

# With --resume an existing dataset is the right --out; a directory without one is not.
RESUME_BAD_OUT = BAD[k.DATASET_OUT][:-1] + [("nothing to resume", st.just("{dir}"))]

VALID = {
    k.OUTPUT_DIR: "{ws}/out", k.DATASET_OUT: "{ws}/new_dataset", k.OUTPUT_FILE: "{ws}/out.json",
    k.DATASET: "{dataset}", k.INPUT_DIR: "{dataset}", k.ESTIMATOR_FILE: "{estimator}",
    k.POLICY_FILE: "{teacher}", k.REPO_ID: "org/name",
}
