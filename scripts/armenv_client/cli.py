"""The learners' choice of backend on the command line, one flag for either:

    --server NAME [--url URL]                       an `armenv serve` over LCM (the default)
    --backend local --model MJCF [--config YAML]    the in-process batch (the module armenv)
        [--task NAME] [--reward KIND] [--max-episode-steps N] [--threads T]

add_backend_arguments(parser) adds them; env_kwargs(args) gives the keyword arguments of
VectorArmEnv / ArmEnv / gymnasium.make_vec for the chosen one (the flags of the other backend
refused with one line).
"""


def add_backend_arguments(p, server_required=False):
    """(argparse parser, whether --server is required for the LCM backend) => the flags added
    (--server and --url only when the parser has none yet)."""
    have = {a.dest for a in p._actions}
    if "server" not in have:
        p.add_argument("--server", default=None,
                       help="the armenv server's name (LCM backend; default: the first heard "
                            "on ARMENV_ANNOUNCE)" + (", required" if server_required else ""))
    if "url" not in have:
        p.add_argument("--url", default=None, help="LCM URL (default: $LCM_DEFAULT_URL)")
    p.add_argument("--backend", choices=("lcm", "local"), default="lcm",
                   help="lcm: a server (--server); local: the envs in this process (--model)")
    p.add_argument("--model", default=None, help="local backend: the MJCF file")
    p.add_argument("--config", default=None, help="local backend: the env config YAML")
    p.add_argument("--task", dest="local_task", default=None,
                   help="local backend: the task (as armenv serve --task)")
    p.add_argument("--reward", dest="local_reward", default=None,
                   help="local backend: a goal task's reward, task, sparse or dense (as armenv "
                        "serve --reward)")
    p.add_argument("--max-episode-steps", dest="local_max_episode_steps", type=int,
                   default=None, help="local backend: the episode length (as armenv serve)")
    p.add_argument("--threads", dest="local_threads", type=int, default=None,
                   help="local backend: the batch's worker threads (default: the cores, at most "
                        "the envs)")
    p.set_defaults(_server_required=server_required)
    return p


def check_backend_arguments(parser, args):
    """(parser, its parsed args) => args; a flag of the other backend (or a missing one) is
    the parser's usage error (one line, exit 2)."""
    try:
        env_kwargs(args)
    except ValueError as e:
        parser.error(str(e))
    return args


def env_kwargs(args):
    """(parsed args) => the env's keyword arguments for the chosen backend; ValueError naming a
    flag given for the other backend or a missing one."""
    if args.backend == "local":
        if args.model is None:
            raise ValueError("--backend local needs --model MJCF")
        if args.server is not None or args.url is not None:
            raise ValueError("--server and --url are the LCM backend's; --backend local runs "
                             "the envs in process (--model)")
        kw = {"backend": "local", "model": args.model}
        for key, value in (("config", args.config), ("reward", args.local_reward),
                           ("task", args.local_task),
                           ("max_episode_steps", args.local_max_episode_steps),
                           ("num_threads", args.local_threads)):
            if value is not None:
                kw[key] = value
        return kw
    given = [flag for flag, v in (("--model", args.model), ("--config", args.config),
                                  ("--task", args.local_task), ("--reward", args.local_reward),
                                  ("--max-episode-steps", args.local_max_episode_steps),
                                  ("--threads", args.local_threads)) if v is not None]
    if given:
        raise ValueError("%s: only with --backend local (over LCM the server's flags set the env)"
                         % ", ".join(given))
    if getattr(args, "_server_required", False) and args.server is None:
        raise ValueError("--server NAME is needed (or --backend local --model MJCF)")
    return {"server": args.server, "url": args.url}
