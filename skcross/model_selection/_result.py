"""ComparisonResult: what compare_models found, as tidy tables and figures."""

import numpy as np
import pandas as pd

from .._docstrings import fill_doc
from ..metrics import (
    per_class_report,
    plot_confusion_matrix,
    plot_fold_scores,
    plot_robustness,
    robustness_report,
)

__all__ = ["ComparisonResult"]

# metrics where less is better
_COSTS = ("fit_time", "predict_time")


class ComparisonResult:
    """Scores of several models on the same outer folds (from :func:`compare_models`).

    Parameters
    ----------
    scores : DataFrame
        Tidy scores: ``model``, ``fold``, ``metric``, ``value``.
    best_params : DataFrame
        ``model``, ``fold``, ``params`` (the chosen grid point, a dict) and
        ``inner_score`` (its mean inner-fold score; NaN when the grid had a
        single candidate and no search ran).
    predictions : DataFrame
        Out-of-fold predictions: ``model``, ``fold``, ``sample`` (row of
        ``X``), ``y_true``, ``y_pred``.
    labels : tuple of str
        The classes, in report order.
    reference : str
        Model the paired differences are taken against by default.
    models : tuple of str
        Model names, in the order compared.

    Attributes
    ----------
    scores, best_params, predictions, labels, reference, models
        As given.

    Examples
    --------
    See :func:`compare_models`; ``print(result)`` shows the summary and the
    paired differences.
    """

    def __init__(self, *, scores, best_params, predictions, labels, reference, models):
        self.scores = scores
        self.best_params = best_params
        self.predictions = predictions
        self.labels = tuple(labels)
        self.reference = reference
        self.models = tuple(models)

    @property
    def metrics(self):
        """Metric names, in the order recorded."""
        return tuple(dict.fromkeys(self.scores["metric"]))

    @property
    def n_folds(self):
        """Number of outer folds."""
        return int(self.scores["fold"].nunique())

    def summary(self):
        """Mean and standard deviation over the outer folds, per model and metric.

        NaN scores (a class absent from a test fold) are left out.

        Returns
        -------
        DataFrame
            Index ``model``; columns ``(metric, "mean" | "std")``.
        """
        stats = self.scores.groupby(["model", "metric"], sort=False)["value"].agg(["mean", "std"])
        table = stats.unstack("metric").swaplevel(axis=1)
        columns = pd.MultiIndex.from_product([self.metrics, ["mean", "std"]])
        return table.reindex(index=list(self.models), columns=columns)

    def summary_table(self, digits=4):
        """Return :meth:`summary` as ``mean ± std`` strings, one column per metric.

        Parameters
        ----------
        digits : int, default=4
            Decimals of the mean and the standard deviation.

        Returns
        -------
        DataFrame
            Indexed by model, one string column per metric.
        """
        summary = self.summary()
        return pd.DataFrame(
            {
                metric: [
                    f"{mean:.{digits}f} ± {std:.{digits}f}"
                    for mean, std in summary[metric].itertuples(index=False)
                ]
                for metric in self.metrics
            },
            index=pd.Index(self.models, name="model"),
        )

    def paired_differences(self, reference=None):
        """Per-fold ``model - reference`` for every other model and metric.

        Parameters
        ----------
        reference : str, optional
            Defaults to :attr:`reference`.

        Returns
        -------
        DataFrame
            Tidy: ``model``, ``fold``, ``metric``, ``value`` (the difference).
        """
        reference = self._check_model(reference or self.reference)
        wide = self.scores.pivot_table(
            index=["fold", "metric"], columns="model", values="value", dropna=False
        )
        others = [model for model in self.models if model != reference]
        diffs = wide[others].sub(wide[reference], axis=0)
        tidy = diffs.stack(future_stack=True).rename("value").reset_index()
        order = {model: k for k, model in enumerate(others)}
        metric_order = {metric: k for k, metric in enumerate(self.metrics)}
        tidy = tidy.sort_values(
            ["model", "fold", "metric"],
            key=lambda col: (
                col.map(order)
                if col.name == "model"
                else col.map(metric_order)
                if col.name == "metric"
                else col
            ),
        )
        return tidy[["model", "fold", "metric", "value"]].reset_index(drop=True)

    def difference_summary(self, reference=None):
        """Compare each model with ``reference``, fold by fold.

        Parameters
        ----------
        reference : str, optional
            Defaults to :attr:`reference`.

        Returns
        -------
        DataFrame
            Index ``(model, metric)``; columns ``mean`` and ``std`` of the
            per-fold differences, ``better`` and ``worse`` (number of folds
            on which the model beats or trails the reference; for the times,
            lower is better) and ``folds``.
        """
        diffs = self.paired_differences(reference)
        lower_is_better = diffs["metric"].isin(_COSTS)
        gain = np.where(lower_is_better, -diffs["value"], diffs["value"])
        diffs = diffs.assign(better=gain > 0, worse=gain < 0, counted=diffs["value"].notna())
        grouped = diffs.groupby(["model", "metric"], sort=False)
        return pd.DataFrame(
            {
                "mean": grouped["value"].mean(),
                "std": grouped["value"].std(),
                "better": grouped["better"].sum(),
                "worse": grouped["worse"].sum(),
                "folds": grouped["counted"].sum(),
            }
        )

    @fill_doc
    def per_class_report(self, model):
        """Return the paper's Table I for ``model``, on its pooled out-of-fold predictions.

        Parameters
        ----------
        %(model)s

        Returns
        -------
        DataFrame
            As :func:`skcross.metrics.per_class_report` returns it.
        """
        rows = self.predictions[self.predictions["model"] == self._check_model(model)]
        return per_class_report(rows["y_true"], rows["y_pred"], labels=self.labels)

    @fill_doc
    def plot_confusion_matrix(self, model, *, normalize=None, ax=None):
        """Plot the confusion matrix of ``model``'s pooled out-of-fold predictions.

        Parameters
        ----------
        %(model)s
        normalize : {"true", "pred", "all"} or None, default=None
            As in :func:`skcross.metrics.plot_confusion_matrix`.
        %(ax)s

        Returns
        -------
        display : sklearn.metrics.ConfusionMatrixDisplay
            The drawn display.
        """
        rows = self.predictions[self.predictions["model"] == self._check_model(model)]
        return plot_confusion_matrix(
            rows["y_true"],
            rows["y_pred"],
            labels=self.labels,
            normalize=normalize,
            ax=ax,
            title=f"{model} (out-of-fold, {self.n_folds} folds)",
        )

    @fill_doc
    def robustness_report(self, model, X, *, layout="coco18", min_confidence=None):
        """Return ``model``'s accuracy by missing keypoints, on its out-of-fold predictions.

        Held out by pedestrian when the comparison was given ``groups``.

        Parameters
        ----------
        %(model)s
        X : array-like or DataFrame
            The raw poses given to :func:`compare_models` (rows in the same order).
        %(layout_min_confidence)s

        Returns
        -------
        DataFrame
            As :func:`skcross.metrics.robustness_report` returns it.
        """
        rows = self.predictions[self.predictions["model"] == self._check_model(model)]
        samples = rows["sample"].to_numpy()
        poses = X.iloc[samples] if hasattr(X, "iloc") else np.asarray(X)[samples]
        return robustness_report(
            rows["y_true"], rows["y_pred"], poses, layout=layout, min_confidence=min_confidence
        )

    @fill_doc
    def plot_robustness(self, model, X, *, layout="coco18", min_confidence=None, ax=None):
        """Plot :meth:`robustness_report` (see :func:`skcross.metrics.plot_robustness`).

        Parameters
        ----------
        %(model)s
        X : array-like or DataFrame
            The raw poses given to :func:`compare_models`.
        %(layout_min_confidence)s
        %(ax)s

        %(returns_ax)s
        """
        report = self.robustness_report(model, X, layout=layout, min_confidence=min_confidence)
        return plot_robustness(report, ax=ax, title=f"{model}: accuracy by missing keypoints")

    @fill_doc
    def plot(self, metric="balanced_accuracy", *, ax=None):
        """Plot each model's ``metric`` on each outer fold (see :func:`plot_fold_scores`).

        Parameters
        ----------
        metric : str, default="balanced_accuracy"
            One of :attr:`metrics`.
        %(ax)s

        %(returns_ax)s
        """
        return plot_fold_scores(self.scores, metric, ax=ax)

    def _check_model(self, model):
        if model not in self.models:
            raise ValueError(
                f"Unknown model {model!r}; the compared models are {list(self.models)}."
            )
        return model

    def __str__(self):
        n_poses = int((self.predictions["model"] == self.models[0]).sum())
        lines = [
            f"ComparisonResult: {len(self.models)} model(s) x {self.n_folds} outer "
            f"fold(s), {n_poses} test poses per model; mean ± std over folds:",
            self.summary_table().T.to_string(),
        ]
        if len(self.models) > 1:
            table = self.difference_summary()
            table = table[~table.index.get_level_values("metric").isin(_COSTS)]
            lines += [
                f"Paired differences (model - {self.reference}) over the outer folds:",
                pd.DataFrame(
                    {
                        "mean": table["mean"].map("{:+.4f}".format),
                        "std": table["std"].map("{:.4f}".format),
                        "better in": [
                            f"{better}/{folds} folds"
                            for better, folds in zip(table["better"], table["folds"], strict=True)
                        ],
                    }
                ).to_string(),
            ]
        return "\n".join(lines)

    def __repr__(self):
        return str(self)
