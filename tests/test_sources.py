import numpy as np
import pytest

from topgrasp.config import load_config
from topgrasp.sources import GROUPS, ConfigError, list_objects, object_seed


def test_builtin_sources_give_disjoint_groups_and_in_range_sizes(config):
    table = list_objects(config)
    assert table["object"].is_unique
    assert set(table["group"]) == set(GROUPS)
    assert (table.loc[table["source"] == "bottles", "group"] == "bottles").all()
    for row in table.itertuples():
        low, high = config["size_range"][row.group]
        assert low <= row.target_extent <= high
    sizes = table[table["group"] != "bottles"].groupby("group").size()
    assert sizes.max() - sizes.min() <= 1  # round robin over the size groups


def test_object_list_is_a_function_of_the_seed(config):
    assert list_objects(config).equals(list_objects(config))
    other = list_objects({**config, "seed": 1})
    assert not list_objects(config)["object"].equals(other["object"])


def test_object_seed_does_not_depend_on_other_objects():
    few = list_objects(load_config({"sources": {"random_urdfs": 0, "named": ["duck"],
                                                "bottles": 0}}))
    many = list_objects(load_config({"sources": {"random_urdfs": 5, "named": ["duck", "mug"],
                                                 "bottles": 2}}))
    assert few.set_index("object").loc["duck", "seed"] == many.set_index("object").loc["duck",
                                                                                      "seed"]
    assert object_seed(0, "duck") != object_seed(1, "duck")


def test_mesh_dir_uses_only_its_meshes_and_groups_csv(tmp_path, config):
    from helpers import write_box

    write_box(tmp_path / "box one.obj", [0.05, 0.05, 0.05])
    write_box(tmp_path / "tall.stl", [0.03, 0.03, 0.2])
    (tmp_path / "notes.txt").write_text("not a mesh")
    (tmp_path / "groups.csv").write_text("file,group\ntall.stl,bottles\n")
    table = list_objects({**config, "mesh_dir": str(tmp_path)}).set_index("object")
    assert sorted(table.index) == ["box_one", "tall"]
    assert table.loc["tall", "group"] == "bottles"
    assert table.loc["box_one", "group"] == ""  # decided by size in preprocessing
    assert np.isnan(table.loc["box_one", "target_extent"])


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"sources": {"named": ["dragon"]}}, "sources.named: unknown object 'dragon'"),
        ({"sources": {"random_urdfs": 5000}}, "sources.random_urdfs: 5000 asked for"),
        ({"sources": {"random_urdfs": 0, "named": [], "bottles": 0}}, "yields no objects"),
        ({"mesh_dir": "/no/such/folder"}, "mesh_dir: /no/such/folder is not a folder"),
    ],
)
def test_bad_sources_name_the_key(overrides, message):
    with pytest.raises(ConfigError, match=message):
        list_objects(load_config(overrides))
