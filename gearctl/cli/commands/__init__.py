"""One module per ``gearctl`` command, each with ``run(args)``: parse the arguments into the
library's, make ONE library call, write through :class:`gearctl.cli.output.Output`, print."""


def load(args):
    """The model of ``args.model`` and the ``--set`` values, checked against it.

    Returns ``(model, params)``, ``params`` the ``--set`` values by name.
    """
    from gearctl.model.files import load_model

    model = load_model(args.model)
    params = dict(args.set or [])
    model.parameter_values(params)  # names and ranges checked now, with the model's message
    return model, params


def workers(args):
    """``--workers``, or every core when it is not given."""
    import os

    return args.workers if args.workers is not None else os.cpu_count() or 1
