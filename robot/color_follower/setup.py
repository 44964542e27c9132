"""ament_python set-up: installs the node and the colorlab library it imports."""

from glob import glob
import os

from setuptools import setup

package_name = 'color_follower'

setup(
    name=package_name,
    version='0.1.0',
    # colorlab/ is a link to the repository's library: one colcon build installs both.
    packages=[package_name, 'colorlab'],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'launch'), glob('launch/*.launch.py')),
        (os.path.join('share', package_name, 'config'),
         glob('config/*.yaml') + glob('config/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='colorlab',
    maintainer_email='colorlab@example.com',
    description='Color object follower for TurtleBot3 Burger on ROS 2 Humble',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'color_follower_node = color_follower.color_follower_node:main',
            'cmd_vel_guard = color_follower.cmd_vel_guard:main',
            'preflight = colorlab.preflight:main',
        ],
    },
)
