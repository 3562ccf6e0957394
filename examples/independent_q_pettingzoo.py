"""Independent tabular Q-learners trained through the PettingZoo interface (scenario a).

Each robot learns its own table over the flat state index the env reports in
``infos[agent]["state"]``: any other learner could be plugged in the same way. This is
the plain loop the minibots kernels run thousands of times faster; it shows the
interface, not the fast path.

    python examples/independent_q_pettingzoo.py --episodes 4000
"""

import argparse

import numpy as np

from minibots.envs import MiniBotsParallelEnv


def greedy(row: np.ndarray, rng: np.random.Generator) -> int:
    """argmax with ties broken uniformly at random."""
    tied = np.flatnonzero(row == row.max())
    return int(tied[0] if len(tied) == 1 else tied[rng.integers(len(tied))])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=4000, help="training episodes")
    parser.add_argument("--tests", type=int, default=200, help="greedy test episodes")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    env = MiniBotsParallelEnv(config={"scenario": "a", "algorithm": "single"})
    rng = np.random.default_rng(args.seed)
    states = int(np.prod(env.observation_space(env.possible_agents[0]).nvec))
    q = {agent: np.zeros((states, 8)) for agent in env.possible_agents}
    gamma, eta = 0.99, 0.1

    def run(episode: int, learn: bool) -> bool:
        eps = 0.3 * (1 - episode / args.episodes) if learn else 0.0
        _, infos = env.reset(seed=args.seed * 1_000_003 + episode + (0 if learn else 10**9))
        state = {a: infos[a]["state"] for a in env.agents}
        arrived = set()
        while env.agents:
            actions = {a: (int(rng.integers(8)) if rng.random() < eps
                           else greedy(q[a][state[a]], rng)) for a in env.agents}
            _, rewards, terms, truncs, infos = env.step(actions)
            for a, action in actions.items():
                s2 = infos[a]["state"]
                if learn:
                    target = rewards[a] + (0.0 if terms[a] else gamma * q[a][s2].max())
                    q[a][state[a], action] += eta * (target - q[a][state[a], action])
                state[a] = s2
                if terms[a] and not infos[a]["failure"] and rewards[a] > 0:
                    arrived.add(a)
        return len(arrived) == len(env.possible_agents)

    for episode in range(args.episodes):
        run(episode, learn=True)
    wins = sum(run(t, learn=False) for t in range(args.tests))
    print(f"scenario a, independent Q through PettingZoo, {args.episodes} training episodes: "
          f"greedy success rate {wins / args.tests:.1%} over {args.tests} test episodes")


if __name__ == "__main__":
    main()
