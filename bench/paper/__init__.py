"""The paper run's shared views: findings, summary report, charts and checks of results.json."""
