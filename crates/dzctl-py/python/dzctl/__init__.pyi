from typing import Any, Optional

from ._dzctl import (
    Controller as Controller,
    DzctlError as DzctlError,
    OutputError as OutputError,
    ParamError as ParamError,
    Run as Run,
    RunError as RunError,
    ScenarioError as ScenarioError,
    StepOutput as StepOutput,
    SweepError as SweepError,
    SweepResult as SweepResult,
    ShardLike,
    SweepLike,
    __version__ as __version__,
    check as check,
    check_sweep as check_sweep,
    compare as compare,
    load_scenario as load_scenario,
    merge as merge,
    reproduce as reproduce,
    run as run,
    sweep_merge as sweep_merge,
)

def sweep(
    sweep: SweepLike,
    *,
    shard: Optional[ShardLike] = None,
    threads: Optional[int] = None,
    client: Optional[Any] = None,
    shards: Optional[int] = None,
) -> SweepResult: ...
