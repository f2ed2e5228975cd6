"""The code MLflow runs to load a logged planner (MLflow's models from code): the model is
this file and the model file it carries, nothing pickled (topgrasp.planner)."""

import mlflow.models

from topgrasp.planner import python_model_class

mlflow.models.set_model(python_model_class()())
