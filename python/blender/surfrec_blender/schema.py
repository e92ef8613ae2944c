"""Blender properties built from surfrec's parameter registry, and the conversion both ways
between them and surfrec's JSON configuration.

`surfrec.components()` lists every kernel, neighbour search, level set, extractor and post step
with its parameters (kind, default, range, choices, description). Each component becomes a
PropertyGroup of its parameters; `SURFREC_PG_params` holds the top-level values, one type enum and
one group per component slot, the particle filter, the post-processing steps, the output format
and the cluster settings of `surfrec slurm`.
"""
import copy
import json

import bpy
import numpy as np

SLOTS = ("kernel", "neighbor_search", "level_set", "extractor")
SLOT_LABELS = {"kernel": "Kernel", "neighbor_search": "Neighbour search", "level_set": "Level set",
               "extractor": "Extractor"}
# The mesh formats surfrec writes (the `output.format` key, which the registry does not describe).
OUTPUT_FORMATS = ("vtk", "ply", "vtp", "obj")
# The `cluster` keys of `surfrec slurm` edited in the panel: (key, kind, description). Empty (0)
# leaves the key to the configuration file or to surfrec slurm's defaults.
CLUSTER_FIELDS = (
    ("account", "string", "cluster project charged for the jobs"),
    ("partition", "string", "Slurm partition (surfrec's default: c23ms)"),
    ("time", "string", "time limit of one array task, HH:MM:SS (default 01:00:00)"),
    ("mem_per_cpu", "string", "memory per CPU (default 3900M)"),
    ("cpus_per_task", "integer", "CPUs per array task = threads of its surfrec batch (default 8)"),
    ("modules", "string_list", "modules to load, comma separated (default GCCcore/13.2.0)"),
)
INT_LIMIT = 2 ** 31 - 1

_classes = []        # the generated classes, registered in order
_schema = None       # surfrec.components() as registered


def prop_name(key):
    """The Blender property of parameter `key` (prefixed: keys such as `lambda` are Python keywords)."""
    return "p_" + key


def use_name(key):
    """The switch of a parameter whose default is null (an unbounded box corner)."""
    return "use_" + key


def _clamp_int(value):
    return int(max(-INT_LIMIT, min(INT_LIMIT, value)))


def _property_for(param):
    """One bpy property for one registry parameter, with its range, default and description."""
    kind, default, text = param["kind"], param.get("default"), param.get("description", "")
    name = param["key"].replace("_", " ")
    if kind == "number":
        return bpy.props.FloatProperty(name=name, description=text, default=float(default or 0.0),
                                       min=max(param["min"], -3e38), max=min(param["max"], 3e38), precision=4)
    if kind == "integer":
        return bpy.props.IntProperty(name=name, description=text, default=_clamp_int(default or 0),
                                     min=_clamp_int(param["min"]), max=_clamp_int(param["max"]))
    if kind == "boolean":
        return bpy.props.BoolProperty(name=name, description=text, default=bool(default))
    if kind == "choice":
        items = [(c, c, "") for c in param["choices"]]
        return bpy.props.EnumProperty(name=name, description=text, items=items, default=default)
    if kind == "vector3":
        return bpy.props.FloatVectorProperty(name=name, description=text, size=3, precision=4,
                                             default=tuple(default) if default else (0.0, 0.0, 0.0))
    if kind == "string_list":
        value = default if isinstance(default, str) else ", ".join(default or [])
        return bpy.props.StringProperty(name=name, description=text + " (comma separated)", default=value)
    return bpy.props.StringProperty(name=name, description=text, default=str(default or ""))


def _group(class_name, params):
    """A PropertyGroup class with one property per parameter (and a switch for nullable ones)."""
    annotations = {}
    for param in params:
        annotations[prop_name(param["key"])] = _property_for(param)
        if param["kind"] == "vector3" and param.get("default") is None:
            annotations[use_name(param["key"])] = bpy.props.BoolProperty(
                name="set " + param["key"].replace("_", " "), description="off: null (unbounded)", default=False)
    cls = type(class_name, (bpy.types.PropertyGroup,), {"__annotations__": annotations})
    _classes.append(cls)
    return cls


def _type_enum(components, text, default=None):
    items = [(c["name"], c["name"], c["description"]) for c in components]
    return bpy.props.EnumProperty(name="type", description=text, items=items,
                                  default=default or components[0]["name"])


def build(schema):
    """Builds (does not register) the classes for `schema` (surfrec.components()); returns the
    params group class that the scene settings point to."""
    global _schema
    _classes.clear()
    _schema = schema
    defaults = _defaults()
    annotations = {}
    for param in schema["top_level"]:
        annotations[prop_name(param["key"])] = _property_for(param)
    for slot in SLOTS:
        annotations[slot + "_type"] = _type_enum(schema[slot], SLOT_LABELS[slot], defaults[slot]["type"])
        for comp in schema[slot]:
            annotations[slot + "_" + comp["name"]] = bpy.props.PointerProperty(
                type=_group("SURFREC_PG_%s_%s" % (slot, comp["name"]), comp["params"]))
    annotations["particle_filter"] = bpy.props.PointerProperty(
        type=_group("SURFREC_PG_particle_filter", schema["particle_filter"]))

    step_annotations = {"type": _type_enum(schema["postprocess"], "post-processing step", "taubin"),
                        "expanded": bpy.props.BoolProperty(name="expanded", default=True)}
    for comp in schema["postprocess"]:
        step_annotations["step_" + comp["name"]] = bpy.props.PointerProperty(
            type=_group("SURFREC_PG_post_%s" % comp["name"], comp["params"]))
    step_class = type("SURFREC_PG_post_step", (bpy.types.PropertyGroup,), {"__annotations__": step_annotations})
    _classes.append(step_class)
    annotations["postprocess"] = bpy.props.CollectionProperty(type=step_class)
    annotations["output_format"] = bpy.props.EnumProperty(
        name="format", description="mesh file format of baked frames (output.format)",
        items=[(f, f, "") for f in OUTPUT_FORMATS], default=defaults["output"]["format"])
    annotations["output_binary"] = bpy.props.BoolProperty(
        name="binary", description="binary rather than ASCII files where the format has both",
        default=defaults["output"]["binary"])
    for key, kind, text in CLUSTER_FIELDS:
        param = {"key": key, "kind": kind, "default": 0 if kind == "integer" else "", "description": text,
                 "min": 0, "max": 100000}
        annotations["cluster_" + key] = _property_for(param)
    params_class = type("SURFREC_PG_params", (bpy.types.PropertyGroup,), {"__annotations__": annotations})
    _classes.append(params_class)
    return params_class


def classes():
    return list(_classes)


def schema():
    return _schema


def _defaults():
    from . import loader
    return loader.module().Config().to_dict()


def components(slot):
    """The registry entries of one slot (e.g. "postprocess")."""
    return _schema[slot] if _schema else []


def component(slot, name):
    for comp in components(slot):
        if comp["name"] == name:
            return comp
    return None


# ---- configuration -> properties ------------------------------------------------------------------

def _set_param(group, param, value):
    key, kind = param["key"], param["kind"]
    if kind == "vector3" and param.get("default") is None:
        setattr(group, use_name(key), bool(value))
        if value:
            setattr(group, prop_name(key), tuple(value))
    elif kind == "string_list":
        setattr(group, prop_name(key), value if isinstance(value, str) else ", ".join(value))
    elif kind == "integer":
        setattr(group, prop_name(key), _clamp_int(value))
    elif kind == "vector3":
        setattr(group, prop_name(key), tuple(value))
    else:
        setattr(group, prop_name(key), value)


def _set_params(group, params, values):
    for param in params:
        if param["key"] in values:
            _set_param(group, param, values[param["key"]])


def load_into(props, config):
    """Sets every property from an effective configuration dict (surfrec.Config(...).to_dict())."""
    _set_params(props, _schema["top_level"], config)
    for slot in SLOTS:
        section = config[slot]
        setattr(props, slot + "_type", section["type"])
        comp = component(slot, section["type"])
        _set_params(getattr(props, slot + "_" + section["type"]), comp["params"], section.get("params", {}))
    _set_params(props.particle_filter, _schema["particle_filter"], config.get("particle_filter", {}))
    props.postprocess.clear()
    for step in config.get("postprocess", []):
        item = props.postprocess.add()
        item.type = step["type"]
        comp = component("postprocess", step["type"])
        _set_params(getattr(item, "step_" + step["type"]), comp["params"], step.get("params", {}))
    props.output_format = config["output"]["format"]
    props.output_binary = bool(config["output"].get("binary", True))
    cluster = config.get("cluster", {})
    for key, kind, _ in CLUSTER_FIELDS:
        value = cluster.get(key, 0 if kind == "integer" else "")
        setattr(props, "cluster_" + key, ", ".join(value) if kind == "string_list" else value)


# ---- properties -> configuration ------------------------------------------------------------------

def _number(value, base):
    """A float property's value for the JSON: the base file's own number when the property (a
    32-bit float) still holds it, else the value rounded to the 7 digits a float32 carries."""
    if isinstance(base, (int, float)) and not isinstance(base, bool) and np.float32(base) == np.float32(value):
        return base
    return float("%.7g" % value)


def _param_value(group, param, base):
    key, kind = param["key"], param["kind"]
    value = getattr(group, prop_name(key))
    if kind == "number":
        return _number(value, base)
    if kind == "integer":
        return int(value)
    if kind == "boolean":
        return bool(value)
    if kind == "vector3":
        if param.get("default") is None and not getattr(group, use_name(key)):
            return None
        base = base if isinstance(base, list) and len(base) == 3 else [None] * 3
        return [_number(v, b) for v, b in zip(value, base)]
    if kind == "string_list":
        text = value.strip()
        return "all" if text == "all" else [s.strip() for s in text.split(",") if s.strip()]
    return value


def _params_dict(group, params, base):
    base = base or {}
    return {p["key"]: _param_value(group, p, base.get(p["key"])) for p in params}


def to_config(props, base):
    """The configuration dict of the properties, on top of `base` (the loaded file's effective
    configuration: its other keys, e.g. a comment or the cluster's extra directives, are kept)."""
    config = copy.deepcopy(base) if base else {}
    config.update(_params_dict(props, _schema["top_level"], base))
    for slot in SLOTS:
        kind = getattr(props, slot + "_type")
        old = (base or {}).get(slot, {})
        old_params = old.get("params", {}) if old.get("type") == kind else {}
        comp = component(slot, kind)
        config[slot] = {"type": kind, "params": _params_dict(getattr(props, slot + "_" + kind), comp["params"], old_params)}
    config["particle_filter"] = _params_dict(props.particle_filter, _schema["particle_filter"],
                                             (base or {}).get("particle_filter"))
    old_steps = (base or {}).get("postprocess", [])
    steps = []
    for index, item in enumerate(props.postprocess):
        old = old_steps[index] if index < len(old_steps) and old_steps[index].get("type") == item.type else {}
        comp = component("postprocess", item.type)
        steps.append({"type": item.type, "params": _params_dict(getattr(item, "step_" + item.type), comp["params"],
                                                                old.get("params"))})
    config["postprocess"] = steps
    config["output"] = {"format": props.output_format, "binary": bool(props.output_binary)}
    cluster = dict((base or {}).get("cluster", {}))
    for key, kind, _ in CLUSTER_FIELDS:
        value = getattr(props, "cluster_" + key)
        if value:
            cluster[key] = [s.strip() for s in value.split(",") if s.strip()] if kind == "string_list" else value
        else:
            cluster.pop(key, None)
    if cluster:
        config["cluster"] = cluster
    return config


def with_attribute_transfer(config):
    """The configuration with a `transfer_attributes` step of every float attribute (velocity among
    them) when it has none: before a final `quads` step, which must stay last."""
    steps = config.get("postprocess", [])
    if any(s["type"] == "transfer_attributes" for s in steps):
        return config
    config = copy.deepcopy(config)
    step = {"type": "transfer_attributes", "params": {"attributes": "all"}}
    at = len(steps) - 1 if steps and steps[-1]["type"] == "quads" else len(steps)
    config["postprocess"].insert(at, step)
    return config


def dumps(config):
    return json.dumps(config, sort_keys=True)
