"""The paper's learned models on torch: the 6-DoF grasp detector, PCR, their training and weights.

Importing this package imports torch; the registry builds these policies lazily so that importing
`harness` or `policies` never does.
"""
