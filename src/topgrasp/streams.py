"""The random streams: which numbers each draw of the pipeline takes, in one place.

Every draw is `np.random.default_rng(key)` of a key that starts with an object's own seed
(the catalog's `seed`, from the config's seed and the object's name). The seed alone keys
what each per-object stage draws for its own file: the object's target size (sources),
preprocess (a generated bottle's shape), render's sensor noise, the grasps' surface sample
and simulate's perturbed trials (the labels). The later stages add a stream id, so that
their draws never repeat the labels' numbers and each is reproducible on its own:

    [object seed, EXECUTION_STREAM, grasp id]   execute: the trials of an executed grasp;
                                                the same grasp meets the same trials whichever
                                                method picks it (paired comparisons)
    [object seed, RANDOM_PICK_STREAM, view]     execute: the `random` reference's pick of a set
    [object seed, VIEWPOINT_STREAM]             closed loop: the unseen viewpoints and their
                                                sensor noise
    [object seed, TRIAL_STREAM, view]           closed loop: the trials of each model's grasp
                                                at a view (every model meets the same ones)
    [object seed, RANDOM_STREAM, view]          closed loop: the `random` reference's grasp
    [object seed, LABEL_FLIP_STREAM, grasp id, view]   train: whether a training template's
                                                label is flipped (training.label_flips; per
                                                grasp, without the view)

Not per object: [config seed, SPLIT_STREAM, group index, repeat] deals a group's objects to
train / test or to its folds in partition `repeat` (split.repeats; topgrasp.dataset), so a
group's split depends on its own objects alone.

A new draw takes a new id here: reusing one would correlate two draws that should not be."""

EXECUTION_STREAM = 1
RANDOM_PICK_STREAM = 2
VIEWPOINT_STREAM = 3
TRIAL_STREAM = 4
RANDOM_STREAM = 5
LABEL_FLIP_STREAM = 6
SPLIT_STREAM = 7
